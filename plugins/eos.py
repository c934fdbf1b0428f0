"""Linear (artificial-compressibility) equation of state, Eq 8: p = c0^2 (rho - rho0).

c0 comes from the material: sqrt(K / rho0) for solids, sqrt(zeta / rho0) for fluids.
``fluid_min_pressure`` optionally bounds the pressure of fluid particles from below (0: the
water takes no tension, so weakly-compressible pressure noise cannot pull on walls or solids).
"""

import numba
from pydantic import Field

from hydrosph.fields import FLUID
from hydrosph.pluginmanager import hookimpl
from hydrosph.terms import ParticleTerm, TermParams


class EOSParams(TermParams):
    fluid_min_pressure: float | None = Field(
        None, ge=-1e9, le=0.0, description="lower bound of the pressure of fluid particles [Pa] "
        "(0 = no tension in the water); null = unbounded")


@numba.njit(inline="always")
def eos_pressure(i, f, c):
    """(p_i,) by Eq 8 with the bound of ``c.bounded`` / ``c.pmin`` on fluids (also used by
    ``interface_coupling``, which needs the fluid's pressure where ``p`` is overridden)."""
    c0 = f.c0[i]
    p = c0 * c0 * (f.rho[i] - f.rho0[i])  # (Eq 8)
    if c.bounded != 0.0 and f.phase[i] == FLUID and p < c.pmin:
        p = c.pmin
    return (p,)


class LinearEOS(ParticleTerm):
    """Pressure from density, p = c0^2 (rho - rho0) (Eq 8)."""

    name = "eos"
    stage = "state"
    equations = "Eq 8"
    reads = ("rho", "rho0", "c0", "phase")
    writes = ("p",)
    Params = EOSParams
    particle = staticmethod(eos_pressure)

    @classmethod
    def constants(cls, params, ctx):
        bounded = params.fluid_min_pressure is not None
        return {"bounded": float(bounded), "pmin": params.fluid_min_pressure if bounded else 0.0}


@hookimpl
def hydrosph_register_terms(registry):
    registry.add_term(LinearEOS)
