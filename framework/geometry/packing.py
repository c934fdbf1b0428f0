"""Body-fitted particles: relaxing a lattice toward a uniform, boundary-conforming distribution
(issue 21; the particle relaxation of SPHinXsys, Zhu, Zhang & Hu 2021, Comput. Phys. Commun.
258, 107276, with the boundary's missing neighbours of its level-set term done analytically).

A lattice cut by a curved outline leaves a staircase: particles closer than dx to each other
on one side of the outline, gaps on the other. Relaxation moves every particle as under a
constant background pressure, a_i = -2 sum_j V_j grad W_ij (uniform spacing is its
equilibrium), plus what the particles beyond the outline would give if the body went on: for a
particle at a distance d inside the outline, 2 Phi(d) along the inward normal, Phi(d) the
integral of W along a line at distance d (the kernel-sum deficit of a half-plane). Each
iteration moves the particles by at most ``step`` dx along their acceleration; a particle that
leaves the shape is put back at dx/4 inside. The particle count stays that of the lattice.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: the Wendland C2 kernel (Wendland 1995), 2D, h = 1.3 dx, support 2h: free of the pairing
#: instability that clumps particles relaxed with the cubic spline (Dehnen & Aly 2012)
H_FACTOR, SIGMA = 1.3, 7.0 / (4.0 * math.pi)


def _w(q: np.ndarray, h: float) -> np.ndarray:
    t = np.clip(1.0 - 0.5 * q, 0.0, None)
    return SIGMA / h ** 2 * t ** 4 * (2.0 * q + 1.0)


def _dw(q: np.ndarray, h: float) -> np.ndarray:
    t = np.clip(1.0 - 0.5 * q, 0.0, None)
    return SIGMA / h ** 3 * (-5.0 * q * t ** 3)


def line_integral(d: np.ndarray, h: float, n: int = 64) -> np.ndarray:
    """Phi(d) = integral over s of W(sqrt(s^2 + d^2)) ds [m-1]: the kernel of a half-plane's
    particles (volume 1 each) felt at a distance d from its edge, differentiated."""
    d = np.abs(np.asarray(d, dtype=np.float64))
    s = np.linspace(0.0, 2.0 * h, n + 1)
    q = np.sqrt(s[None, :] ** 2 + d[:, None] ** 2) / h
    vals = _w(q, h)
    return 2.0 * np.trapezoid(vals, s, axis=1)


@dataclass(frozen=True)
class PackingReport:
    """What a packing did: iterations, the largest move [m], and the spacing before and after
    (the nearest-neighbour distance's spread, std / mean)."""

    iterations: int
    moved_max: float
    spread_before: float
    spread_after: float


def _spread(x: np.ndarray) -> float:
    from scipy.spatial import cKDTree

    d, _ = cKDTree(x).query(x, k=2)
    return float(np.std(d[:, 1]) / np.mean(d[:, 1]))


def _accelerations(x: np.ndarray, shape, dx: float, h: float) -> np.ndarray:
    from scipy.spatial import cKDTree

    pairs = cKDTree(x).query_pairs(2.0 * h, output_type="ndarray")
    a = np.zeros_like(x)
    if len(pairs):
        i, j = pairs[:, 0], pairs[:, 1]
        r = x[i] - x[j]
        dist = np.maximum(np.hypot(r[:, 0], r[:, 1]), 1e-12 * dx)
        f = (-2.0 * dx ** 2 * _dw(dist / h, h) / dist)[:, None] * r  # repulsive
        np.add.at(a, i, f)
        np.add.at(a, j, -f)
    d = shape.distance(x)
    near = d < 2.0 * h
    if near.any():
        a[near] += 2.0 * line_integral(d[near], h)[:, None] * _inward(shape, x[near], dx)
    return a


def _inward(shape, x: np.ndarray, dx: float) -> np.ndarray:
    """The unit inward normal at ``x``: the signed distance's gradient (central differences)."""
    eps = 1e-3 * dx
    g = np.column_stack([shape.distance(x + [eps, 0.0]) - shape.distance(x - [eps, 0.0]),
                         shape.distance(x + [0.0, eps]) - shape.distance(x - [0.0, eps])]) / (2 * eps)
    return g / np.maximum(np.hypot(g[:, 0], g[:, 1]), 1e-12)[:, None]


def pack(x: np.ndarray, shape, dx: float, iterations: int = 200, step: float = 0.05,
         fixed: np.ndarray | None = None) -> tuple[np.ndarray, PackingReport]:
    """Relax the positions ``x`` (n, 2) of a body filling ``shape``; ``fixed`` particles stay."""
    h = H_FACTOR * dx
    x = np.array(x, dtype=np.float64)
    start = x.copy()
    free = np.ones(len(x), dtype=bool) if fixed is None else ~np.asarray(fixed, dtype=bool)
    before = _spread(x)
    for _ in range(iterations):
        a = _accelerations(x, shape, dx, h)
        amax = float(np.max(np.hypot(a[free, 0], a[free, 1]))) if free.any() else 0.0
        if amax == 0.0:
            break
        x[free] += step * dx * a[free] / amax
        out = free & (shape.distance(x) < 0.25 * dx)
        if out.any():  # back inside, at dx/4 from the outline along its inward normal
            y = x[out]
            x[out] = y + (0.25 * dx - shape.distance(y))[:, None] * _inward(shape, y, dx)
    moved = float(np.max(np.hypot(*(x - start).T))) if len(x) else 0.0
    return x, PackingReport(iterations, moved, before, _spread(x))
