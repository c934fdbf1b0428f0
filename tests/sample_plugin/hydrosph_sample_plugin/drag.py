"""A linear drag body force, a = -k v: the worked example of docs/plugin-author.md."""

import numba
from pydantic import Field

import hydrosph
from hydrosph.terms import ParticleTerm, TermParams


class LinearDragParams(TermParams):
    k: float = Field(10.0, ge=0.0, description="drag rate k [s-1]")


@numba.njit(inline="always")
def _drag(i, f, c):
    return (-c.k * f.v[i, 0], -c.k * f.v[i, 1])


class LinearDrag(ParticleTerm):
    """Linear drag a = -k v (sample plugin)."""

    name = "linear_drag"
    stage = "external"
    reads = ("v",)
    accumulates = ("a",)
    Params = LinearDragParams
    particle = staticmethod(_drag)


@hydrosph.hookimpl
def hydrosph_register_terms(registry):
    registry.add_term(LinearDrag)
