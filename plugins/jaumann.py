"""Hooke's law with the Jaumann stress rate, Eq 5-7 (plane strain, 2D):

    d tau_ij/dt = 2 G (D_ij - delta_ij D_mm / 3) + tau_ik w_jk + tau_kj w_ik
    D_ij = (dv_i/dx_j + dv_j/dx_i) / 2,   w_ij = (dv_i/dx_j - dv_j/dx_i) / 2

In 2D with w_xy = -w_yx = w and w_xx = w_yy = 0 the rotation terms are
    xx: +2 tau_xy w,   yy: -2 tau_xy w,   xy: w (tau_yy - tau_xx).
The factor 1/3 is the paper's (plane strain: D_zz = 0, tau_zz = -(tau_xx + tau_yy)).
A rigid rotation (D = 0) therefore creates no stress and only rotates existing stress.
"""

import numba

from hydrosph.pluginmanager import hookimpl
from hydrosph.terms import ParticleTerm, TermParams


@numba.njit(inline="always")
def _particle(i, f, c):
    g = f.grad_v
    t = f.tau
    G = f.G[i]
    dxx = g[i, 0]
    dyy = g[i, 3]
    dxy = 0.5 * (g[i, 1] + g[i, 2])          # (Eq 6)
    w = 0.5 * (g[i, 1] - g[i, 2])            # (Eq 7) w_xy
    tr = (dxx + dyy) / 3.0
    txy = t[i, 1]
    return (
        2.0 * G * (dxx - tr) + 2.0 * txy * w,  # (Eq 5)
        2.0 * G * dxy + w * (t[i, 2] - t[i, 0]),
        2.0 * G * (dyy - tr) - 2.0 * txy * w,
    )


class JaumannStressRate(ParticleTerm):
    """Deviatoric stress rate of an elastic solid (Eq 5-7)."""

    name = "jaumann"
    stage = "constitutive"
    equations = "Eq 5-7"
    reads = ("grad_v", "tau", "G")
    accumulates = ("dtau",)
    Params = TermParams
    particle = staticmethod(_particle)


@hookimpl
def hydrosph_register_terms(registry):
    registry.add_term(JaumannStressRate)
