"""Momentum equation with the full stress, Eq 12 with Eq 3 (sigma = -p I + tau):

    dv_i/dt = sum_j m_j (sigma_i / rho_i^2 + sigma_j / rho_j^2) . grad_i W_ij

Antisymmetric in i <-> j with the plain gradient, so it conserves total momentum exactly. The body
returns the pair's S_ij = (sigma_i / rho_i^2 + sigma_j / rho_j^2) . grad_i W_ij (S_ji = -S_ij); the
engine adds m_j S_ij to i and, evaluating the pair once, -m_i S_ij to j (``pair_weight``).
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
    return (sxx * gx + sxy * gy, sxy * gx + syy * gy)                   # times m_j (Eq 12)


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
    pair_symmetry = "antisymmetric"
    pair_weight = "m"
    Params = TermParams
    pair = staticmethod(_pair)


@hookimpl
def hydrosph_register_terms(registry):
    registry.add_term(Momentum)
