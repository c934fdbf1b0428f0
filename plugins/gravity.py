"""Gravity as a body force: a_i += g (the f_i of Eq 2)."""

import numba
from pydantic import Field

from hydrosph.pluginmanager import hookimpl
from hydrosph.terms import ParticleTerm, TermParams


class GravityParams(TermParams):
    gx: float = Field(0.0, ge=-1e4, le=1e4, description="x component of gravity [m s-2]")
    gy: float = Field(-9.81, ge=-1e4, le=1e4, description="y component of gravity [m s-2]")


@numba.njit(inline="always")
def _particle(i, f, c):
    return (c.gx, c.gy)


class Gravity(ParticleTerm):
    """Uniform gravitational acceleration (external force f_i of Eq 2)."""

    name = "gravity"
    stage = "external"
    equations = "Eq 2"
    reads = ()
    accumulates = ("a",)
    Params = GravityParams
    particle = staticmethod(_particle)


@hookimpl
def hydrosph_register_terms(registry):
    registry.add_term(Gravity)
