"""Continuity equation, Eq 11: d rho_i / dt = sum_j m_j v_ij . grad_i W_ij."""

import numba

from hydrosph.pluginmanager import hookimpl
from hydrosph.terms import PairTerm, TermParams


@numba.njit(inline="always")
def _pair(i, j, xij, yij, r, w, gx, gy, f, c):
    v = f.v
    return (f.m[j] * ((v[i, 0] - v[j, 0]) * gx + (v[i, 1] - v[j, 1]) * gy),)  # (Eq 11)


class Continuity(PairTerm):
    """Density rate from the velocity divergence (Eq 11)."""

    name = "continuity"
    stage = "interaction"
    equations = "Eq 11"
    reads = ("v", "m")
    accumulates = ("drho",)
    Params = TermParams
    pair = staticmethod(_pair)


@hookimpl
def hydrosph_register_terms(registry):
    registry.add_term(Continuity)
