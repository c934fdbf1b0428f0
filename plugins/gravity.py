"""Gravity as a body force: a_i += g (the f_i of Eq 2), and the hydrostatic initial state.

A fluid body that its case gives a free-surface height (``CaseGeometry.hydrostatic``) and no
initial density starts in hydrostatic balance when gravity is enabled: the density of Eq 8
inverted for p = rho0 |g| (surface - y),

    rho = rho0 (1 + |g| (surface - y) / c0^2),

so that releasing the water excites no pressure wave from the start-up.
"""

import math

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


def gravity_of(ctx) -> tuple[float, float]:
    """(gx, gy) of the enabled ``gravity`` term, (0, 0) without it: for terms that follow it
    (``reads_params = ("gravity",)``)."""
    g = ctx.terms.get("gravity")
    return (g.gx, g.gy) if g is not None else (0.0, 0.0)


class Gravity(ParticleTerm):
    """Uniform gravitational acceleration (external force f_i of Eq 2)."""

    name = "gravity"
    stage = "external"
    equations = "Eq 2"
    reads = ()
    accumulates = ("a",)
    Params = GravityParams
    particle = staticmethod(_particle)

    @classmethod
    def initial_state(cls, params: GravityParams, init) -> None:
        gabs = math.hypot(params.gx, params.gy)
        for body in init.free_surface_bodies():  # hydrostatic start (Eq 8 inverted)
            rho0, c0 = body.props["rho0"], body.props["c0"]
            init.arrays["rho"][body.rows] = rho0 * (
                1.0 + gabs * (body.surface - body.x[:, 1]) / c0 ** 2)


@hookimpl
def hydrosph_register_terms(registry):
    registry.add_term(Gravity)
