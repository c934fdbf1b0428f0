"""Momentum equation with the full stress, Eq 12 with Eq 3 (sigma = -p I + tau):

    dv_i/dt = sum_j m_j (sigma_i / rho_i^2 + sigma_j / rho_j^2) . grad_i W_ij

Antisymmetric in i <-> j with the plain gradient, so it conserves total momentum exactly.
Artificial viscosity and artificial stress (the extra terms of Eq 17) are separate plugins.
"""

import numba

from hydrosph.pluginmanager import hookimpl
from hydrosph.terms import BULK_PAIRS, MOVING, PairTerm, TermParams


@numba.njit(inline="always")
def _pair(i, j, xij, yij, r, w, gx, gy, f, c):
    p = f.p
    tau = f.tau
    ri2 = 1.0 / (f.rho[i] * f.rho[i])
    rj2 = 1.0 / (f.rho[j] * f.rho[j])
    sxx = (tau[i, 0] - p[i]) * ri2 + (tau[j, 0] - p[j]) * rj2   # (Eq 3, 12)
    sxy = tau[i, 1] * ri2 + tau[j, 1] * rj2
    syy = (tau[i, 2] - p[i]) * ri2 + (tau[j, 2] - p[j]) * rj2
    mj = f.m[j]
    return (mj * (sxx * gx + sxy * gy), mj * (sxy * gx + syy * gy))


class Momentum(PairTerm):
    """Acceleration from the pressure and deviatoric stress (Eq 12, 3)."""

    name = "momentum"
    stage = "interaction"
    default_on = MOVING
    default_between = BULK_PAIRS
    #: plain by default: with KGC the force loses its i<->j antisymmetry and the rings case
    #: fractures (docs/physics.md, "Where KGC is applied"); override with terms.<name>.gradient
    gradient = "plain"
    equations = "Eq 12, 3"
    reads = ("p", "tau", "rho", "m")
    accumulates = ("a",)
    Params = TermParams
    pair = staticmethod(_pair)


@hookimpl
def hydrosph_register_terms(registry):
    registry.add_term(Momentum)
