"""Smoothing kernels (2D). Each kernel: ``w(r, h)`` and ``dwdr(r, h)``, support ``support*h``.

cubic_spline: Monaghan & Lattanzio (1985), sigma = 10 / (7 pi h^2), support 2h.
wendland_c2:  Wendland (1995) C2, sigma = 7 / (4 pi h^2), support 2h.
"""

import math

import numba

from hydrosph.kinds import Kernel
from hydrosph.pluginmanager import hookimpl

_CS = 10.0 / (7.0 * math.pi)
_WC2 = 7.0 / (4.0 * math.pi)


@numba.njit(inline="always", cache=True)
def cubic_w(r, h):
    q = r / h
    s = _CS / (h * h)
    if q < 1.0:
        return s * (1.0 - 1.5 * q * q + 0.75 * q * q * q)
    if q < 2.0:
        t = 2.0 - q
        return s * 0.25 * t * t * t
    return 0.0


@numba.njit(inline="always", cache=True)
def cubic_dwdr(r, h):
    q = r / h
    s = _CS / (h * h * h)
    if q < 1.0:
        return s * (-3.0 * q + 2.25 * q * q)
    if q < 2.0:
        t = 2.0 - q
        return -0.75 * s * t * t
    return 0.0


@numba.njit(inline="always", cache=True)
def wendland_w(r, h):
    q = r / h
    if q >= 2.0:
        return 0.0
    t = 1.0 - 0.5 * q
    return _WC2 / (h * h) * t * t * t * t * (2.0 * q + 1.0)


@numba.njit(inline="always", cache=True)
def wendland_dwdr(r, h):
    q = r / h
    if q >= 2.0:
        return 0.0
    t = 1.0 - 0.5 * q
    return -5.0 * q * _WC2 / (h * h * h) * t * t * t


class CubicSpline(Kernel):
    """Cubic B-spline (M4) kernel, the default."""

    type = "cubic_spline"
    support = 2.0
    w = staticmethod(cubic_w)
    dwdr = staticmethod(cubic_dwdr)


class WendlandC2(Kernel):
    """Wendland C2 kernel (no pairing instability, smoother gradients)."""

    type = "wendland_c2"
    support = 2.0
    w = staticmethod(wendland_w)
    dwdr = staticmethod(wendland_dwdr)


@hookimpl
def hydrosph_register_kernels(registry):
    registry.add_kernel(CubicSpline)
    registry.add_kernel(WendlandC2)
