"""A fluid-solid pressure coupling that does not depend on the density ratio (beyond the paper;
an alternative to Eq 12 across materials, for ablation both stay).

With Eq 12 across materials a water particle i next to a solid particle j feels
m_j (sigma_i / rho_i^2 + sigma_j / rho_j^2) . grad W: the solid's mass m_j = rho_s V_j and its
own stress. For a solid denser than water the push is rho_s / rho_w times what a water
neighbour in the same place would give (1.25-1.45x measured at the elastic plate), so the
first water layer stands off 1.5-2 dx from the plate, and the water feels the solid's stiff
pressure, so the interface is as stiff as the solid (docs/validation.md).

Here the water sees the solid's particles as a moving wall, as hydrosph's walls already are
(Adami, Hu & Adams 2012, J. Comput. Phys. 231, Eq 27-28): each solid particle s gets a pressure
extrapolated from its fluid neighbours f (term ``interface_pressure``, stage ``boundary``)

    p_s = [ sum_f p_f W_sf + g . sum_f rho_f r_sf W_sf ] / sum_f W_sf,   r_sf = x_s - x_f

(clipped at 0 with ``no_tension``, as for walls), and in each fluid-solid pair the density the
fluid particle's equation of state gives it, rho_s* = rho0_f + p_s / c0_f^2 (Adami Eq 28; Eq 8
is linear; the fluid's pressure in the extrapolation is Eq 8 with `eos`'s bound, computed
here because ``wall_pressure`` overrides p in the same stage). The pair force (term ``interface_coupling``, stage ``interaction``, plain gradient)

    F_fs = - M_f M_s (p_f / rho_f^2 + p_s / rho_s*^2) grad_f W_fs,   M_f = m_f,  M_s = rho_s* V_s

acts on the fluid particle and, with the opposite sign, on the solid particle (a_f = F_fs / m_f,
a_s = -F_fs / m_s): the same expression from both sides, so the coupled system's momentum is
conserved to round-off, and no solid density or solid stress enters it. Adami's extrapolation
has (g - a_s) where a_s is the wall's acceleration; a term cannot read the previous evaluation's
acceleration (accumulators are zeroed before each evaluation, and a constraint sees state only),
so a_s is left out: rho |a_s| h is 1-5 % of the interface pressure at the impact (|a_s| up to
~50 m/s^2, h = 1.3 mm), less elsewhere. Replace the fluid-solid pairs of ``momentum``
with it (``momentum.between`` without ``[fluid, solid]``); continuity (Eq 11/31), artificial
viscosity and the repulsion of Eq 27-30 are unchanged.

Use it with the total-Lagrangian solid (``total_lagrangian``). With the updated-Lagrangian solid
of Eq 5-7 the solid-fluid pairs of Eq 12 also complete the solid's own stress divergence at its
wetted surface; without them the gate of paper 3.2 fractures at 0.04 s (docs/validation.md).
"""

import numba
from pydantic import Field

from hydrosph.fields import FLUID, FieldSpec
from hydrosph.pluginmanager import hookimpl
from hydrosph.plugins.eos import LinearEOS, eos_pressure
from hydrosph.plugins.gravity import gravity_of
from hydrosph.plugins.walls import extrapolation_finish
from hydrosph.terms import PairTerm, PlanContext, TermParams


class InterfaceCouplingParams(TermParams):
    no_tension: bool = Field(True, description="clip negative extrapolated solid pressures to "
                             "zero, as for walls (water leaving a solid does not stick to it)")


@numba.njit(inline="always")
def _pressure_pair(i, j, xij, yij, r, w, gx, gy, f, c):
    # i: solid particle, j: fluid neighbour; xij = x_s - x_f. p_j from Eq 8 as `eos` has it
    # (this stage's `wall_pressure` overrides p on walls, so p itself is not read here)
    pj = eos_pressure(j, f, c)[0]
    return (w, w * (pj + f.rho[j] * (c.gx * xij + c.gy * yij)))


class InterfacePressure(PairTerm):
    """Pressure of solid particles extrapolated from the fluid around them (Adami 2012)."""

    name = "interface_pressure"
    stage = "boundary"
    equations = "Adami 2012 Eq 27"
    gradient = "plain"
    reads = ("rho", "rho0", "c0", "phase")
    writes = ("fs_weight", "p_fs")
    default_on = ("solid",)
    default_between = (("solid", "fluid"),)
    reads_params = ("gravity", "eos")
    fields = (FieldSpec("fs_weight", "m-2", "kernel sum of the fluid neighbours of a solid "
                        "particle"),
              FieldSpec("p_fs", "Pa", "pressure of a solid particle as the fluid sees it "
                        "(extrapolated from the fluid)"))
    Params = InterfaceCouplingParams
    pair = staticmethod(_pressure_pair)
    finish = staticmethod(extrapolation_finish)

    @classmethod
    def constants(cls, params, ctx: PlanContext):
        gx, gy = gravity_of(ctx)
        eos = ctx.terms.get("eos")
        bound = LinearEOS.constants(eos, ctx) if eos is not None else {"bounded": 0.0,
                                                                        "pmin": 0.0}
        return {"no_tension": float(params.no_tension), "gx": gx, "gy": gy, **bound}


@numba.njit(inline="always")
def _force(f, fl, so, mi):
    """-M_f M_s (p_f / rho_f^2 + p_s / rho_s*^2) / m_i for fluid particle fl, solid so."""
    c0 = f.c0[fl]
    rs = f.rho0[fl] + f.p_fs[so] / (c0 * c0)          # Adami Eq 28, the fluid's Eq 8
    rf = f.rho[fl]
    coef = f.p[fl] / (rf * rf) + f.p_fs[so] / (rs * rs)
    ms = rs * f.m[so] / f.rho[so]                      # rho_s* V_s
    return -ms * f.m[fl] * coef / mi


@numba.njit(inline="always")
def _coupling_pair(i, j, xij, yij, r, w, gx, gy, f, c):
    # F_i = -M_f M_s coef grad_i W; a_i = F_i / m_i (the same F from both sides)
    if f.phase[i] == FLUID:
        s = _force(f, i, j, f.m[i])
    else:
        s = _force(f, j, i, f.m[i])
    return (s * gx, s * gy)


class InterfaceCoupling(PairTerm):
    """Fluid-solid pressure force with the solid seen as a moving wall (density-ratio free)."""

    name = "interface_coupling"
    stage = "interaction"
    equations = "Adami 2012 Eq 27-28 at a moving solid"
    gradient = "plain"
    reads = ("p", "rho", "m", "p_fs", "rho0", "c0", "phase")
    accumulates = ("a",)
    default_on = ("fluid", "solid")
    default_between = (("fluid", "solid"),)
    companions = (InterfacePressure,)
    Params = InterfaceCouplingParams
    pair = staticmethod(_coupling_pair)


@hookimpl
def hydrosph_register_terms(registry):
    registry.add_term(InterfaceCoupling)
