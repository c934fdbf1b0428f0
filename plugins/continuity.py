"""Continuity equation, Eq 11, with the interface correction of Eq 31 (CD-FSIT):

    d rho_i / dt = sum_j m_j v_ij . grad_i W_ij                        same material (Eq 11)
    d rho_i / dt = sum_j m_j v_ij . grad_i W_ij  rho_i / rho_j          different materials (Eq 31)

The ratio balances the under- (or over-) estimated contribution of a neighbour of another,
lighter (or denser) material; with equal densities Eq 31 is Eq 11. ``interface_correction:
false`` uses Eq 11 for every pair.
"""

import numba
from pydantic import Field

from hydrosph.pluginmanager import hookimpl
from hydrosph.terms import BULK_PAIRS, MOVING, PairTerm, TermParams


class ContinuityParams(TermParams):
    interface_correction: bool = Field(
        True, description="apply the density ratio rho_i/rho_j of Eq 31 to pairs of different "
        "materials")


@numba.njit(inline="always")
def _pair(i, j, xij, yij, r, w, gx, gy, f, c):
    v = f.v
    d = f.m[j] * ((v[i, 0] - v[j, 0]) * gx + (v[i, 1] - v[j, 1]) * gy)  # (Eq 11)
    if c.interface_correction != 0.0 and f.mat[i] != f.mat[j]:
        d *= f.rho[i] / f.rho[j]                                          # (Eq 31)
    return (d,)


class Continuity(PairTerm):
    """Density rate from the velocity divergence (Eq 11; Eq 31 across materials)."""

    name = "continuity"
    stage = "interaction"
    default_on = MOVING
    default_between = BULK_PAIRS
    equations = "Eq 11, 31"
    reads = ("v", "m", "rho", "mat")
    accumulates = ("drho",)
    Params = ContinuityParams
    pair = staticmethod(_pair)


@hookimpl
def hydrosph_register_terms(registry):
    registry.add_term(Continuity)
