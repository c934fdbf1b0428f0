"""Density floor for a fluid that takes no tension (a constraint after each time step).

With ``eos.fluid_min_pressure`` the water's pressure stops at p_min once its density falls
below rho_floor = rho0 + p_min / c0^2 (rho0 for p_min = 0). Below that the density changes no
force through the EOS, but it still sets the particle's volume m / rho, which weighs every pair
sum (Eq 11-14, 18). A free-surface particle in a diverging flow - a corner of the falling
column, the tip of the jet, a film left on a receding solid - keeps a positive velocity
divergence with no pressure to stop it, so its continuity density (Eq 11) drifts down without
bound (measured: 75 kg m-3 at the elastic gate's tip after 0.16 s, then 2.5e3 m/s). This term
sets

    rho_i = max(rho_i, rho0_i + p_min / c0_i^2)

on the fluid after every step, the same bound that density re-initialisation for free surfaces
applies (e.g. SPHinXsys' free-surface density summation, rho = max(rho_sum, rho0)). Mass is
untouched; only particles whose pressure is already at p_min are changed, so the bulk and every
compressed region see no difference. Not in Liu, Shao & Li (2013), who give no treatment of
splash densities; see docs/physics.md.
"""

import numba
from pydantic import Field

from hydrosph.errors import ConfigError
from hydrosph.fields import FLUID
from hydrosph.pluginmanager import hookimpl
from hydrosph.terms import ParticleTerm, PlanContext, TermParams


class DensityFloorParams(TermParams):
    pressure: float | None = Field(
        None, ge=-1e9, le=0.0,
        description="pressure at the floor [Pa]: the density never falls below rho0 + "
        "pressure / c0^2; null = the EOS bound `terms.eos.fluid_min_pressure` (which must be "
        "set when `eos` is enabled); at most that bound")


@numba.njit(inline="always")
def _particle(i, f, c):
    rho = f.rho[i]
    if f.phase[i] != FLUID:  # fluids only (the EOS bounds only their pressure), whatever `on` says
        return (rho,)
    c0 = f.c0[i]
    floor = f.rho0[i] + c.pressure / (c0 * c0)
    return (rho if rho > floor else floor,)


class DensityFloor(ParticleTerm):
    """Lower bound of the fluid density where the EOS pressure is at its lower bound."""

    name = "density_floor"
    stage = "constraint"
    equations = "bound of Eq 8 / Eq 11"
    reads = ("rho", "rho0", "c0", "phase")
    constrains = ("rho",)
    default_on = ("fluid",)
    reads_params = ("eos",)  # the floor follows the EOS bound fluid_min_pressure
    Params = DensityFloorParams
    particle = staticmethod(_particle)

    @classmethod
    def constants(cls, params, ctx: PlanContext):
        eos = ctx.terms.get("eos")
        bound = getattr(eos, "fluid_min_pressure", None) if eos is not None else None
        p = params.pressure
        if eos is not None and bound is None:
            raise ConfigError(
                "terms.density_floor: terms.eos.fluid_min_pressure is null (the water takes "
                "tension, so no density is pressure-free); set terms.eos.fluid_min_pressure "
                "(e.g. 0) or disable terms.density_floor")
        if p is None:
            if bound is None:
                raise ConfigError(
                    "terms.density_floor.pressure: required when no `eos` term is enabled (the "
                    "pressure at which your equation of state stops falling)")
            p = bound
        elif bound is not None and p > bound:
            raise ConfigError(
                f"terms.density_floor.pressure = {p:g} Pa is above terms.eos.fluid_min_pressure "
                f"= {bound:g} Pa: the floor would change particles whose pressure is not at its "
                f"bound; use a value <= {bound:g} or leave it null")
        return {"pressure": float(p)}


@hookimpl
def hydrosph_register_terms(registry):
    registry.add_term(DensityFloor)
