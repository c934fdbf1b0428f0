"""XSPH velocity correction (Monaghan 1989), used by Gray, Monaghan & Swift (2001) for solids:

    dx_i/dt = v_i + eps sum_j (m_j / rho_ij) (v_j - v_i) W_ij,     rho_ij = (rho_i + rho_j) / 2

Particles move with a locally averaged velocity, which keeps them ordered in strongly deformed
solids; momentum and the velocity field themselves are not changed. Not part of Liu, Shao & Li
(2013); off unless a config enables it (``terms.xsph``).
"""

import numba
from pydantic import Field

from hydrosph.pluginmanager import hookimpl
from hydrosph.terms import BULK_PAIRS, MOVING, PairTerm, TermParams


class XSPHParams(TermParams):
    eps: float = Field(0.5, ge=0.0, le=1.0, description="XSPH coefficient epsilon [1]")


@numba.njit(inline="always")
def _pair(i, j, xij, yij, r, w, gx, gy, f, c):
    v = f.v
    s = c.eps / (0.5 * (f.rho[i] + f.rho[j])) * w  # times m_j
    return (s * (v[j, 0] - v[i, 0]), s * (v[j, 1] - v[i, 1]))


class XSPH(PairTerm):
    """XSPH drift-velocity correction (Monaghan 1989)."""

    name = "xsph"
    stage = "interaction"
    default_on = MOVING
    default_between = BULK_PAIRS
    equations = "Monaghan 1989"
    gradient = "plain"
    reads = ("v", "m", "rho")
    accumulates = ("v_extra",)
    pair_symmetry = "antisymmetric"
    pair_weight = "m"
    Params = XSPHParams
    pair = staticmethod(_pair)


@hookimpl
def hydrosph_register_terms(registry):
    registry.add_term(XSPH)
