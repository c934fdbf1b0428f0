"""Kernel gradient correction, KGC (Liu, Shao & Li 2013, Eq 15-16).

    grad^C_i W_ij = L(r_i) grad_i W_ij,
    L(r_i) = [ sum_j V_j (x_j - x_i) (x) grad_i W_ij ]^-1     (2x2, V_j = m_j / rho_j)

With full kernel support the bracket is the identity; with the correction the SPH gradient
sum_j V_j (f_j - f_i) grad^C W_ij reproduces the gradient of any linear field exactly.

Fallback: where the bracket is far from the identity - truncated support at a free surface
(det ~ 0.5), corners (~0.1), isolated particles and sparse splashes (~0) - its inverse amplifies
noise. If its determinant is below ``min_determinant`` (default 0.7; the full-support value is
1), L is the identity there: the plain kernel gradient is used for that particle. Measured on
the rubber rings at paper resolution: with the correction also at the free surface (0.05) the
rings tear at their outer fibre at t ~ 0.8 ms; with 0.7 they stay intact (docs/physics.md).
"""

import numba
from pydantic import Field

from hydrosph.fields import TENSOR2, FieldSpec
from hydrosph.pluginmanager import hookimpl
from hydrosph.terms import BULK_PAIRS, PairTerm, TermParams


class KGCParams(TermParams):
    min_determinant: float = Field(
        0.7, ge=0.0, le=1.0,
        description="fall back to the plain gradient where det(L^-1) is below this [1]; "
        "full support gives 1")


@numba.njit(inline="always")
def _pair(i, j, xij, yij, r, w, gx, gy, f, c):
    # (Eq 16) entries: x_ji dW/dx_i, y_ji dW/dx_i, x_ji dW/dy_i, y_ji dW/dy_i (times V_j,
    # pair_weight: symmetric in i <-> j, so the half-pair engine evaluates each pair once)
    return (-xij * gx, -yij * gx, -xij * gy, -yij * gy)


@numba.njit(inline="always")
def _finish(i, s, f, c):
    det = s[0] * s[3] - s[1] * s[2]
    if det < c.min_determinant:
        return (1.0, 0.0, 0.0, 1.0)
    inv = 1.0 / det
    return (s[3] * inv, -s[1] * inv, -s[2] * inv, s[0] * inv)


class KernelGradientCorrection(PairTerm):
    """Kernel gradient correction matrix L (Eq 15-16)."""

    name = "kgc"
    stage = "correction"
    default_between = BULK_PAIRS
    equations = "Eq 15-16"
    gradient = "plain"
    reads = ("x", "m", "rho")
    writes = ("L",)
    pair_symmetry = "symmetric"
    pair_weight = "m/rho"
    provides = ("corrected_gradient",)
    gradient_correction = "L"  # pair terms then get L_i grad W (Eq 15)
    fields = (FieldSpec("L", "1", "KGC correction matrix (Eq 16)", TENSOR2),)
    Params = KGCParams
    pair = staticmethod(_pair)
    finish = staticmethod(_finish)


@hookimpl
def hydrosph_register_terms(registry):
    registry.add_term(KernelGradientCorrection)
