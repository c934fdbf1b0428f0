"""Soft repulsive force between approaching particles (CD-SBT / CD-FSIT), Eq 27-30:

    F_ij = 0.01 c^2 chi f(eta) x_ij / r_ij^2                                   (Eq 27)
    eta = r_ij / (0.75 h)                                                      (Eq 28)
    chi = 1 - r_ij / dd  for 0 < r_ij < dd, else 0  (dd: initial spacing dx)   (Eq 29)
    f = 2/3 (eta <= 2/3); 2 eta - 1.5 eta^2 (<= 1); 0.5 (2 - eta)^2 (< 2); 0    (Eq 30)

F_ij has units of acceleration. So that the pair forces are equal and opposite also between
particles of different masses (fluid vs solid), it is applied with the pair's reduced mass:
a_i = F_ij * 2 m_j / (m_i + m_j), hence m_i a_i = -m_j a_j; for equal masses a_i = F_ij.
c is ``sound_speed`` if given, else max(c0_i, c0_j). Restrict it with ``between``, e.g.
``between: [[water, rubber]]``.
"""

import numba
from pydantic import Field

from hydrosph.pluginmanager import hookimpl
from hydrosph.terms import PairTerm, PlanContext, TermParams


class RepulsionParams(TermParams):
    strength: float = Field(0.01, ge=0.0, le=10.0, description="coefficient of Eq 27 [1] (paper: 0.01)")
    sound_speed: float | None = Field(
        None, gt=0, le=1e5, description="c of Eq 27 [m s-1]; null = max(c0_i, c0_j)")


@numba.njit(inline="always")
def _pair(i, j, xij, yij, r, w, gx, gy, f, c):
    if r >= c.dd:
        return (0.0, 0.0)
    chi = 1.0 - r / c.dd                                        # (Eq 29)
    eta = r / (0.75 * c.h)                                      # (Eq 28)
    if eta <= 2.0 / 3.0:                                        # (Eq 30)
        fe = 2.0 / 3.0
    elif eta <= 1.0:
        fe = 2.0 * eta - 1.5 * eta * eta
    elif eta < 2.0:
        fe = 0.5 * (2.0 - eta) * (2.0 - eta)
    else:
        return (0.0, 0.0)
    cs = c.c if c.c > 0.0 else max(f.c0[i], f.c0[j])
    s = c.strength * cs * cs * chi * fe / (r * r) * (2.0 / (f.m[i] + f.m[j]))  # (Eq 27)
    return (s * xij, s * yij)                                   # times m_j


class Repulsion(PairTerm):
    """Soft repulsive force of CD-SBT / CD-FSIT (Eq 27-30)."""

    name = "repulsion"
    stage = "interaction"
    equations = "Eq 27-30"
    gradient = "plain"
    reads = ("c0", "m")
    accumulates = ("a",)
    pair_symmetry = "antisymmetric"
    pair_weight = "m"
    Params = RepulsionParams
    pair = staticmethod(_pair)

    @classmethod
    def constants(cls, params, ctx: PlanContext):
        return {"strength": params.strength, "c": params.sound_speed or 0.0, "dd": ctx.dx,
                "h": ctx.h}


@hookimpl
def hydrosph_register_terms(registry):
    registry.add_term(Repulsion)
