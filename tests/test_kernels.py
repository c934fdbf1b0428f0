import numpy as np
import pytest

from hydrosph.plugins.kernels import CubicSpline, WendlandC2
from hydrosph.testing.naive import cubic

KERNELS = [CubicSpline, WendlandC2]


@pytest.mark.parametrize("K", KERNELS)
def test_normalised_on_a_lattice(K):
    h, dx = 1.0, 0.05
    g = np.arange(-3, 3 + dx / 2, dx)
    X, Y = np.meshgrid(g, g)
    r = np.hypot(X, Y).ravel()
    total = sum(K.w(float(ri), h) for ri in r) * dx * dx
    assert abs(total - 1.0) < 1e-3


@pytest.mark.parametrize("K", KERNELS)
def test_gradient_is_derivative_and_points_inward(K):
    h = 0.7
    for r in np.linspace(0.01, 1.99 * h, 37):
        num = (K.w(r + 1e-7, h) - K.w(r - 1e-7, h)) / 2e-7
        assert K.dwdr(r, h) == pytest.approx(num, rel=1e-5, abs=1e-8)
        assert K.dwdr(r, h) < 0  # W decreases outward: grad_i W_ij points from j to i times <0
    assert K.w(2.0 * h, h) == 0.0 and K.dwdr(2.0 * h, h) == 0.0
    assert K.w(2.5 * h, h) == 0.0


def test_cubic_matches_naive_formula():
    r = np.linspace(0, 2.5, 50)
    w, dw = cubic(r, 1.1)
    assert np.allclose([CubicSpline.w(x, 1.1) for x in r], w, rtol=1e-14)
    assert np.allclose([CubicSpline.dwdr(x, 1.1) for x in r], dw, rtol=1e-14)
