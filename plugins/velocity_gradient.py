"""Velocity gradient, the SPH form behind Eq 6-7 and Eq 14:

    (dv_k/dx_l)_i = sum_j V_j (v_j - v_i)_k (grad_i W_ij)_l,     V_j = m_j / rho_j

With KGC this is exact for a linear velocity field. Components: xx = dvx/dx, xy = dvx/dy,
yx = dvy/dx, yy = dvy/dy.
"""

import numba

from hydrosph.fields import TENSOR2, FieldSpec
from hydrosph.pluginmanager import hookimpl
from hydrosph.terms import BULK_PAIRS, MOVING, PairTerm, TermParams


@numba.njit(inline="always")
def _pair(i, j, xij, yij, r, w, gx, gy, f, c):
    v = f.v
    dvx = v[j, 0] - v[i, 0]
    dvy = v[j, 1] - v[i, 1]
    return (dvx * gx, dvx * gy, dvy * gx, dvy * gy)  # times V_j = m_j / rho_j


class VelocityGradient(PairTerm):
    """Velocity gradient tensor (input of Eq 5-7)."""

    name = "velocity_gradient"
    stage = "interaction"
    default_on = MOVING
    default_between = BULK_PAIRS
    equations = "Eq 6-7, 14"
    reads = ("v", "m", "rho")
    writes = ("grad_v",)
    pair_symmetry = "symmetric"
    pair_weight = "m/rho"
    fields = (FieldSpec("grad_v", "s-1", "velocity gradient dv_k/dx_l", TENSOR2),)
    Params = TermParams
    pair = staticmethod(_pair)


@hookimpl
def hydrosph_register_terms(registry):
    registry.add_term(VelocityGradient)
