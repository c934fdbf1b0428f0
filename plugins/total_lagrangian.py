"""Total-Lagrangian elastic solid (beyond the paper): term ``total_lagrangian``.

Liu, Shao & Li (2013) move solids with the updated-Lagrangian SPH of Eq 5-7, 12 (Jaumann rate
of the Cauchy stress, gradients in the current configuration). Thin structures a few particles
across come out too compliant in bending with it (docs/validation.md: stiffness ratio 0.54 at 6
particles across). The total-Lagrangian form evaluates every solid sum in the *initial*
configuration X (field ``x0``), with the kernel correction of that configuration, so linear
displacement fields are reproduced exactly at every particle, surface included
(e.g. Vignjevic et al. 2006; the solid of SPHinXsys):

    B_i   = [ sum_j V_j (X_j - X_i) (x) grad W(X_ij) ]^-T          (correction, stage correction)
    F_i   = sum_j V_j (x_j - x_i) (x) B_i grad W(X_ij)              (deformation gradient)
    E     = (F^T F - I) / 2,   S = lambda tr(E) I + 2 mu E,   P = F S   (Saint Venant-Kirchhoff,
                                                                     plane strain; stage boundary)
    sigma = P F^T / J,  sigma_zz = lambda tr(E) / J,  J = det F    (Cauchy stress, for the output:
    tau_tl = sigma - tr(sigma) I / 3 (xx, xy, yy)                   the solid's von Mises stress)
    dv_i/dt = sum_j V_j / rho0_i (P_i B_i + P_j B_j) grad W(X_ij)    (stage interaction)
              + hourglass control (after Ganzenmueller 2015, parameter ``hourglass``, below)

with V_j = m_j / rho0_j, lambda = K - 2G/3, mu = G (K = rho0 c0^2 and G from the material). The
pair force is antisymmetric: momentum is conserved exactly. Rigid rotations give E = 0 and no
stress. F comes from positions, not from a rate, so the solid needs no ``velocity_gradient``
and ``jaumann``; disable those, ``artificial_stress`` and the solid-solid pairs of ``momentum``
for the solids this term moves (configs/elastic_plate_impact_tl.yaml). Only particles of the
same body interact through it: contact between solid bodies needs ``repulsion`` (or the
solid-solid pairs of ``momentum``). The sums run over the current neighbour pairs (B is
recomputed each evaluation from x0, at the cost of a few operations per solid pair): a pair of
the initial support whose current distance exceeds the support 2h drops out of B, F and the
force together - on a regular lattice with h = 1.3 dx from about 16 % strain on - so the form is
meant for elastic strains, not fracture. The solid's ``rho`` (continuity) and ``p`` (EOS) still
serve the fluid-solid pairs (Eq 12, 31). Its stress is not ``tau`` (which stays zero): the
deviatoric Cauchy stress ``tau_tl`` is written to every frame (``deviatoric_stress_tl``), and
``hydrosph export`` and ``plot`` take the solid's von Mises stress from it.
"""

import math

import numba
from pydantic import Field

from hydrosph.errors import ConfigError
from hydrosph.fields import SYM2, TENSOR2, FieldSpec
from hydrosph.pluginmanager import hookimpl
from hydrosph.plugins.kernels import cubic_dwdr, cubic_w, wendland_dwdr, wendland_w
from hydrosph.terms import PairTerm, PlanContext, TermParams

_KERNELS = {"cubic_spline": 0.0, "wendland_c2": 1.0}


class TotalLagrangianParams(TermParams):
    min_determinant: float = Field(
        1e-3, ge=0.0, le=1.0,
        description="a particle whose det B^-1 is below this [1] (nearly isolated) carries no "
        "stress (B = 0, F = I); full support gives 1")
    hourglass: float = Field(
        30.0, ge=0.0, le=200.0,
        description="hourglass control coefficient alpha [1] (after Ganzenmueller 2015): a pair "
        "force G alpha/2 V_i V_j W(X_ij)/|X_ij|^2 against the part of the pair's separation "
        "that the deformation gradients F_i, F_j do not explain (zero for every affine motion); "
        "0 = off. The default 30 puts the free-free bending frequency of the plate (paper 3.3, "
        "nu = 0) and of the gate (paper 3.2, nu = 0.4) within 1 % of the continuum (cubic "
        "spline, h = 1.3 dx; docs/physics.md)")


@numba.njit(inline="always")
def _grad0(i, j, f, c):
    """grad_i W at the initial separation X_i - X_j; zero outside the support and between
    different bodies (two solids that start side by side are not glued together)."""
    dx = f.x0[i, 0] - f.x0[j, 0]
    dy = f.x0[i, 1] - f.x0[j, 1]
    r0 = math.sqrt(dx * dx + dy * dy)
    if r0 == 0.0 or r0 >= c.support or f.group[i] != f.group[j]:
        return 0.0, 0.0, dx, dy
    if c.kernel == 0.0:
        d = cubic_dwdr(r0, c.h) / r0
    else:
        d = wendland_dwdr(r0, c.h) / r0
    return d * dx, d * dy, dx, dy


@numba.njit(inline="always")
def _correction_pair(i, j, xij, yij, r, w, gx, gy, f, c):
    g0x, g0y, dx, dy = _grad0(i, j, f, c)
    v = f.m[j] / f.rho0[j]
    # A_ab = sum_j V_j (X_j - X_i)_a (grad W)_b
    return (-dx * g0x * v, -dx * g0y * v, -dy * g0x * v, -dy * g0y * v)


@numba.njit(inline="always")
def _correction_finish(i, s, f, c):
    det = s[0] * s[3] - s[1] * s[2]
    if det < c.min_determinant:  # (nearly) isolated: B = 0, so F = I and the particle has no
        return (0.0, 0.0, 0.0, 0.0)  # stress (an uncorrected F would be rank-deficient)
    inv = 1.0 / det
    return (s[3] * inv, -s[2] * inv, -s[1] * inv, s[0] * inv)   # B = A^-T


@numba.njit(inline="always")
def _stress_pair(i, j, xij, yij, r, w, gx, gy, f, c):
    g0x, g0y, _, _ = _grad0(i, j, f, c)
    B = f.B0
    tx = B[i, 0] * g0x + B[i, 1] * g0y
    ty = B[i, 2] * g0x + B[i, 3] * g0y
    v = f.m[j] / f.rho0[j]
    # F_ab = sum_j V_j (x_j - x_i)_a (B_i grad W)_b; xij = x_i - x_j (PK1, tau_tl: in finish)
    return (-xij * tx * v, -xij * ty * v, -yij * tx * v, -yij * ty * v, 0.0, 0.0, 0.0, 0.0,
            0.0, 0.0, 0.0)


@numba.njit(inline="always")
def _stress_finish(i, s, f, c):
    f00 = s[0]
    f01 = s[1]
    f10 = s[2]
    f11 = s[3]
    if f00 == 0.0 and f01 == 0.0 and f10 == 0.0 and f11 == 0.0:  # no solid neighbour
        f00 = 1.0
        f11 = 1.0
    mu = f.G[i]
    lam = f.rho0[i] * f.c0[i] * f.c0[i] - 2.0 * mu / 3.0
    e00 = 0.5 * (f00 * f00 + f10 * f10 - 1.0)        # E = (F^T F - I) / 2
    e01 = 0.5 * (f00 * f01 + f10 * f11)
    e11 = 0.5 * (f01 * f01 + f11 * f11 - 1.0)
    tr = lam * (e00 + e11)
    s00 = tr + 2.0 * mu * e00                        # S = lambda tr(E) I + 2 mu E
    s01 = 2.0 * mu * e01
    s11 = tr + 2.0 * mu * e11
    p00 = f00 * s00 + f01 * s01                      # P = F S
    p01 = f00 * s01 + f01 * s11
    p10 = f10 * s00 + f11 * s01
    p11 = f10 * s01 + f11 * s11
    det = f00 * f11 - f01 * f10                      # J; an inverted particle shows no stress
    inv = 1.0 / det if det > 0.0 else 0.0
    c00 = (p00 * f00 + p01 * f01) * inv              # sigma = P F^T / J, sigma_zz = S_zz / J
    c01 = (p00 * f10 + p01 * f11) * inv
    c11 = (p10 * f10 + p11 * f11) * inv
    mean = (c00 + c11 + tr * inv) / 3.0
    return (f00, f01, f10, f11, p00, p01, p10, p11, c00 - mean, c01, c11 - mean)


@numba.njit(inline="always")
def _force_pair(i, j, xij, yij, r, w, gx, gy, f, c):
    g0x, g0y, dx0, dy0 = _grad0(i, j, f, c)
    P = f.PK1
    B = f.B0
    m00 = (P[i, 0] * B[i, 0] + P[i, 1] * B[i, 2]) + (P[j, 0] * B[j, 0] + P[j, 1] * B[j, 2])
    m01 = (P[i, 0] * B[i, 1] + P[i, 1] * B[i, 3]) + (P[j, 0] * B[j, 1] + P[j, 1] * B[j, 3])
    m10 = (P[i, 2] * B[i, 0] + P[i, 3] * B[i, 2]) + (P[j, 2] * B[j, 0] + P[j, 3] * B[j, 2])
    m11 = (P[i, 2] * B[i, 1] + P[i, 3] * B[i, 3]) + (P[j, 2] * B[j, 1] + P[j, 3] * B[j, 3])
    k = f.m[j] / f.rho0[j] / f.rho0[i]
    ax = k * (m00 * g0x + m01 * g0y)
    ay = k * (m10 * g0x + m11 * g0y)
    if c.hourglass > 0.0 and (g0x != 0.0 or g0y != 0.0) and r > 0.0:
        ax, ay = _hourglass(i, j, xij, yij, r, dx0, dy0, ax, ay, k, f, c)
    return (ax, ay)


@numba.njit(inline="always")
def _hourglass(i, j, xij, yij, r, dx, dy, ax, ay, k, f, c):
    """Hourglass control of Ganzenmueller (2015): the deformation gradients predict the pair's
    separation x_i - x_j = F (X_i - X_j); a spring along the current separation acts on the
    misfit s = ((F_i + F_j) X_ij - 2 x_ij) . x_ij / r, seen from both ends. Zero for affine
    motion (F exact), antisymmetric in i, j (momentum conserved). (dx, dy) = X_i - X_j."""
    r02 = dx * dx + dy * dy
    F = f.F
    px = (F[i, 0] + F[j, 0]) * dx + (F[i, 1] + F[j, 1]) * dy - 2.0 * xij
    py = (F[i, 2] + F[j, 2]) * dx + (F[i, 3] + F[j, 3]) * dy - 2.0 * yij
    s = (px * xij + py * yij) / r
    if c.kernel == 0.0:
        w = cubic_w(math.sqrt(r02), c.h)
    else:
        w = wendland_w(math.sqrt(r02), c.h)
    # scaled with the shear modulus of the pair (Ganzenmueller: Young's modulus; with G one
    # alpha serves nu = 0 and nu = 0.4 alike, docs/physics.md)
    # a_i = f_i / m_i = alpha/2 G V_j / rho0_i W / |X|^2 s x_ij / r; k = V_j / rho0_i
    g = 0.25 * c.hourglass * (f.G[i] + f.G[j]) * k * w / r02 * s / r
    return ax + g * xij, ay + g * yij


class _TotalLagrangianTerm(PairTerm):
    """What the three total-Lagrangian terms share: solid-solid pairs, reference-kernel constants."""

    gradient = "plain"
    equations = "TL-SPH (not in the paper)"
    default_on = ("solid",)
    default_between = (("solid", "solid"),)
    Params = TotalLagrangianParams

    @classmethod
    def constants(cls, params, ctx: PlanContext) -> dict[str, float]:
        kernel = getattr(ctx.kernel, "type", None)
        if kernel not in _KERNELS:
            raise ConfigError(f"terms.total_lagrangian: kernel '{kernel}' is not supported; use "
                              f"kernel.type {' or '.join(_KERNELS)}")
        return {"h": ctx.h, "support": ctx.kernel.support * ctx.h, "kernel": _KERNELS[kernel],
                "min_determinant": params.min_determinant, "hourglass": params.hourglass}


class TotalLagrangianCorrection(_TotalLagrangianTerm):
    """Kernel correction B of the initial configuration (total-Lagrangian solid)."""

    name = "total_lagrangian_correction"
    stage = "correction"
    reads = ("x0", "m", "rho0", "group")
    writes = ("B0",)
    fields = (FieldSpec("B0", "1", "kernel correction matrix of the initial configuration",
                        TENSOR2),)
    pair = staticmethod(_correction_pair)
    finish = staticmethod(_correction_finish)


class TotalLagrangianStress(_TotalLagrangianTerm):
    """Deformation gradient F and first Piola-Kirchhoff stress P (Saint Venant-Kirchhoff)."""

    name = "total_lagrangian_stress"
    stage = "boundary"
    reads = ("x", "x0", "B0", "m", "rho0", "c0", "G", "group")
    writes = ("F", "PK1", "tau_tl")
    fields = (FieldSpec("F", "1", "deformation gradient", TENSOR2),
              FieldSpec("PK1", "Pa", "first Piola-Kirchhoff stress", TENSOR2),
              FieldSpec("tau_tl", "Pa", "deviatoric Cauchy stress of the total-Lagrangian "
                        "solid, dev(P F^T / J) (plane strain, zz = -(xx + yy))", SYM2,
                        output_name="deviatoric_stress_tl", solid_stress=True))
    pair = staticmethod(_stress_pair)
    finish = staticmethod(_stress_finish)


class TotalLagrangian(_TotalLagrangianTerm):
    """Elastic solid force in the initial configuration (total-Lagrangian SPH)."""

    name = "total_lagrangian"
    stage = "interaction"
    reads = ("PK1", "B0", "F", "x0", "m", "rho0", "G", "group")
    accumulates = ("a",)
    companions = (TotalLagrangianCorrection, TotalLagrangianStress)
    pair = staticmethod(_force_pair)


@hookimpl
def hydrosph_register_terms(registry):
    registry.add_term(TotalLagrangian)
