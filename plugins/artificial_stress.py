"""Artificial stress against the tensile instability (Gray, Monaghan & Swift 2001), Eq 19-26.

Per particle (companion term ``artificial_stress_tensor``, stage ``state``), from the total
stress sigma = -p I + tau:
    tan 2 theta = 2 sigma_xy / (sigma_xx - sigma_yy)                               (Eq 22)
    sigma'_xx = c^2 sigma_xx + 2 s c sigma_xy + s^2 sigma_yy                        (Eq 20)
    sigma'_yy = s^2 sigma_xx - 2 s c sigma_xy + c^2 sigma_yy                        (Eq 21)
    R'_kk = -e sigma'_kk / rho^2 if sigma'_kk > 0 (tension), else 0                 (Eq 23)
    R_xx = c^2 R'_xx + s^2 R'_yy,  R_yy = s^2 R'_xx + c^2 R'_yy,  R_xy = s c (R'_xx - R'_yy)  (24-26)
(the paper prints +2sc in Eq 21; the rotation into principal axes needs -2sc, as in Gray 2001).

Per pair (this term, stage ``interaction``):
    dv_i/dt += sum_j m_j (R_i + R_j) f_ij^q . grad_i W_ij,  f_ij = W(r_ij) / W(dx)    (Eq 19)
with dx the initial particle spacing.
"""

import math

import numba
from pydantic import Field

from hydrosph.fields import SYM2, FieldSpec
from hydrosph.pluginmanager import hookimpl
from hydrosph.terms import BULK_PAIRS, MOVING, PairTerm, ParticleTerm, PlanContext, TermParams


class ArtificialStressParams(TermParams):
    e: float = Field(0.3, ge=0.0, le=2.0, description="artificial stress coefficient e [1] (Eq 23)")
    q: float = Field(4.0, gt=0.0, le=12.0, description="exponent q of f = W(r)/W(dx) [1] (Eq 19)")


@numba.njit(inline="always")
def _tensor(i, f, c):
    rho = f.rho[i]
    p = f.p[i]
    sxx = f.tau[i, 0] - p
    sxy = f.tau[i, 1]
    syy = f.tau[i, 2] - p
    theta = 0.5 * math.atan2(2.0 * sxy, sxx - syy)          # (Eq 22)
    cs = math.cos(theta)
    sn = math.sin(theta)
    c2 = cs * cs
    s2 = sn * sn
    sc = sn * cs
    pxx = c2 * sxx + 2.0 * sc * sxy + s2 * syy               # (Eq 20)
    pyy = s2 * sxx - 2.0 * sc * sxy + c2 * syy               # (Eq 21, sign as in Gray 2001)
    irho2 = 1.0 / (rho * rho)
    rxx = -c.e * pxx * irho2 if pxx > 0.0 else 0.0           # (Eq 23)
    ryy = -c.e * pyy * irho2 if pyy > 0.0 else 0.0
    return (c2 * rxx + s2 * ryy, sc * (rxx - ryy), s2 * rxx + c2 * ryy)  # (Eq 24-26)


@numba.njit(inline="always")
def _pair(i, j, xij, yij, r, w, gx, gy, f, c):
    R = f.R
    fq = (w * c.inv_wdx) ** c.q                              # (Eq 19)
    rxx = R[i, 0] + R[j, 0]
    rxy = R[i, 1] + R[j, 1]
    ryy = R[i, 2] + R[j, 2]
    return (fq * (rxx * gx + rxy * gy), fq * (rxy * gx + ryy * gy))  # times m_j (Eq 19)


class ArtificialStressTensor(ParticleTerm):
    """Per-particle artificial stress R (Eq 20-26); enabled with ``artificial_stress``."""

    name = "artificial_stress_tensor"
    stage = "state"
    equations = "Eq 20-26"
    reads = ("p", "tau", "rho")
    writes = ("R",)
    fields = (FieldSpec("R", "m5 kg-1 s-2", "artificial stress R/rho^2 (Eq 23-26)", SYM2),)
    Params = ArtificialStressParams
    particle = staticmethod(_tensor)


class ArtificialStress(PairTerm):
    """Artificial stress force (Eq 19)."""

    name = "artificial_stress"
    stage = "interaction"
    default_on = MOVING
    default_between = BULK_PAIRS
    #: plain by default: with KGC the force loses its i<->j antisymmetry and the rings case
    #: fractures (docs/physics.md, "Where KGC is applied"); override with terms.<name>.gradient
    gradient = "plain"
    equations = "Eq 19-26"
    reads = ("R", "m")
    accumulates = ("a",)
    pair_symmetry = "antisymmetric"
    pair_weight = "m"
    companions = (ArtificialStressTensor,)
    Params = ArtificialStressParams
    pair = staticmethod(_pair)

    @classmethod
    def constants(cls, params, ctx: PlanContext):
        wdx = float(ctx.kernel.w(ctx.dx, ctx.h))
        return {"e": params.e, "q": params.q, "inv_wdx": 1.0 / wdx}


@hookimpl
def hydrosph_register_terms(registry):
    registry.add_term(ArtificialStress)
