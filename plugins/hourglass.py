"""Hourglass control for the paper's (updated-Lagrangian) solid (beyond the paper): term
``hourglass_control``.

The collocated SPH gradient of Eq 6-7 does not see a displacement that alternates from one
particle to the next: with v_j - v_i equal for the neighbours on both sides and an antisymmetric
kernel gradient, sum_j V_j (v_j - v_i) (x) grad W_ij cancels. Such zero-energy (hourglass)
modes cost no stress, so a bending solid partly relaxes into them and comes out too compliant:
in the clamped cantilever of docs/validation.md the columns of particles pair up into a
staircase across the thickness and the paper's solid vibrates 11-23 % slower than the continuum
at 5-20 particles across, without converging. The total-Lagrangian solid has the same modes and
controls them (``total_lagrangian.hourglass``, after Ganzenmueller 2015); this term puts the same
control on the updated-Lagrangian solid, leaving its stress (Jaumann rate, Eq 5-7) and its
momentum equation (Eq 12) as they are:

    F_i   = sum_j V_j (x_j - x_i) (x) B_i grad W(X_ij)             (from the positions, x0 = X)
    s_ij  = ((F_i + F_j) X_ij - 2 x_ij) . x_ij / |x_ij|             (misfit of the pair's separation)
    dv_i/dt += alpha/4 (G_i + G_j) V_j / rho0_i W(X_ij) / |X_ij|^2 s_ij x_ij / |x_ij|

zero for every affine motion (F exact there), antisymmetric in i, j (momentum conserved). F and
B are the total-Lagrangian term's companions (``total_lagrangian_correction``,
``total_lagrangian_stress``), over the pairs of the same body within the initial support; enable
it on the bodies the paper's solid moves, not together with ``total_lagrangian``, which has its
own control.

Its coefficient is the parameter ``hourglass``, default 2, not the total-Lagrangian solid's 30
(with 30 the plate is 2.2x too stiff): alpha = 2 puts the clamped plate within 2.6 % of the
continuum at 5-20 particles across, and makes the gate 20-31 % too stiff (docs/validation.md). A
diagnostic and an ablation option, off in every config; not a calibrated fix.
"""

import numba
from pydantic import Field

from hydrosph.pluginmanager import hookimpl
from hydrosph.plugins.total_lagrangian import (TotalLagrangianCorrection, TotalLagrangianParams,
                                               TotalLagrangianStress, _grad0, _hourglass,
                                               _TotalLagrangianTerm)


class HourglassControlParams(TotalLagrangianParams):
    hourglass: float = Field(
        2.0, ge=0.0, le=200.0,
        description="hourglass control coefficient alpha [1] of the paper's solid (the "
        "total-Lagrangian control, after Ganzenmueller 2015). The default 2 puts the clamped "
        "plate of paper 3.3 within 2.6 % of the continuum's bending period at 5-20 particles "
        "across; it makes the gate of 3.2 20-31 % too stiff (docs/validation.md)")


@numba.njit(inline="always")
def _pair(i, j, xij, yij, r, w, gx, gy, f, c):
    g0x, g0y, dx0, dy0 = _grad0(i, j, f, c)
    if (g0x == 0.0 and g0y == 0.0) or r == 0.0:
        return (0.0, 0.0)
    k = f.m[j] / f.rho0[j] / f.rho0[i]
    return _hourglass(i, j, xij, yij, r, dx0, dy0, 0.0, 0.0, k, f, c)


class HourglassControl(_TotalLagrangianTerm):
    """Hourglass control of the updated-Lagrangian solid (after Ganzenmueller 2015)."""

    name = "hourglass_control"
    stage = "interaction"
    equations = "Ganzenmueller 2015 (not in the paper)"
    reads = ("F", "x0", "m", "rho0", "G", "group")
    accumulates = ("a",)
    companions = (TotalLagrangianCorrection, TotalLagrangianStress)
    Params = HourglassControlParams
    pair = staticmethod(_pair)


@hookimpl
def hydrosph_register_terms(registry):
    registry.add_term(HourglassControl)
