#!/usr/bin/env python3
"""Continuum reference for the plate of paper 3.3 and the gate of 3.2 (docs/validation/
cantilever.py): plane-strain finite elements, nothing of hydrosph.

    python docs/validation/plate_fem.py [--structure plate|gate] [--elements 6 40]

The structure (docs/validation/structures.py: plate 0.012 m x 0.08 m, E = 1e6 Pa, nu = 0,
rho = 2500 kg m-3; gate 0.005 m x 0.079 m, E = 11.96 MPa, nu = 0.40, rho = 1100 kg m-3) is meshed
with 9-node quadratic (Lagrange) quadrilaterals, 3 x 3 Gauss points, consistent mass. Printed,
against Euler-Bernoulli with the plane-strain modulus E / (1 - nu^2):

* the first free-free bending frequency and the stiffness ratio (T_Euler-Bernoulli / T)^2 that
  cantilever.py --free measures for the SPH solid (Euler-Bernoulli neglects shear and rotary
  inertia; the continuum gives 0.874 for the plate, L/t = 6.7, and 0.969 for the gate);
* the static tip deflection clamped along the base (every node of y = 0 fixed) under the
  uniform lateral body force 10 m s-2, against Euler-Bernoulli's q L^4 / (8 E I) (plate 1.018x:
  shear deflection; gate 0.996x);
* the first clamped-free frequency.

Dense NumPy linear algebra (a few hundred unknowns), a second or two.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from structures import STRUCTURES, Structure  # noqa: E402

GX = 10.0


def _shape(r: float, s: float):
    """9-node Lagrange shape functions and their derivatives at (r, s) in [-1, 1]^2, nodes
    numbered row by row (s outer)."""
    lag = lambda t: np.array([t * (t - 1) / 2, 1 - t * t, t * (t + 1) / 2])
    dlag = lambda t: np.array([t - 0.5, -2 * t, t + 0.5])
    return (np.outer(lag(s), lag(r)).ravel(), np.outer(lag(s), dlag(r)).ravel(),
            np.outer(dlag(s), lag(r)).ravel())


def assemble(st: Structure, nex: int, ney: int):
    """Stiffness K, mass M and body-force vector f of an nex x ney mesh; node coordinates."""
    nx, ny = 2 * nex + 1, 2 * ney + 1
    xs = np.linspace(-st.thickness / 2, st.thickness / 2, nx)
    ys = np.linspace(0.0, st.length, ny)
    xy = np.array([[x, y] for y in ys for x in xs])
    E, NU, RHO = st.young, st.poisson, st.density
    lam, mu = E * NU / ((1 + NU) * (1 - 2 * NU)), E / (2 * (1 + NU))
    D = np.array([[lam + 2 * mu, lam, 0.0], [lam, lam + 2 * mu, 0.0], [0.0, 0.0, mu]])
    g = np.sqrt(0.6)
    gauss = [(-g, 5 / 9), (0.0, 8 / 9), (g, 5 / 9)]
    n = 2 * len(xy)
    K, M, f = np.zeros((n, n)), np.zeros((n, n)), np.zeros(n)
    for ey in range(ney):
        for ex in range(nex):
            nodes = [(2 * ey + b) * nx + 2 * ex + a for b in range(3) for a in range(3)]
            dofs = np.array([[2 * k, 2 * k + 1] for k in nodes]).ravel()
            xe = xy[nodes]
            for r, wr in gauss:
                for s, ws in gauss:
                    N, dr, ds = _shape(r, s)
                    J = np.array([dr @ xe, ds @ xe])
                    grad = np.linalg.solve(J, np.vstack([dr, ds]))
                    Bm = np.zeros((3, 18))
                    Bm[0, 0::2], Bm[1, 1::2] = grad[0], grad[1]
                    Bm[2, 0::2], Bm[2, 1::2] = grad[1], grad[0]
                    Nm = np.zeros((2, 18))
                    Nm[0, 0::2], Nm[1, 1::2] = N, N
                    w = wr * ws * np.linalg.det(J)
                    K[np.ix_(dofs, dofs)] += w * Bm.T @ D @ Bm
                    M[np.ix_(dofs, dofs)] += w * RHO * Nm.T @ Nm
                    f[dofs] += w * RHO * GX * Nm[0]
    return K, M, f, xy, nx


def frequencies(K: np.ndarray, M: np.ndarray, count: int) -> np.ndarray:
    """The lowest `count` natural frequencies [Hz] of K u = w^2 M u (Cholesky reduction)."""
    C = np.linalg.cholesky(M)
    Ci = np.linalg.inv(C)
    w2 = np.linalg.eigvalsh(Ci @ K @ Ci.T)[:count]
    return np.sqrt(np.abs(w2)) / (2 * np.pi)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--structure", choices=sorted(STRUCTURES), default="plate")
    ap.add_argument("--elements", type=int, nargs=2, default=[6, 40], metavar=("ACROSS", "ALONG"))
    a = ap.parse_args()
    st = STRUCTURES[a.structure]
    K, M, f, xy, nx = assemble(st, *a.elements)
    for line in report(st, K, M, f, xy, nx):
        print(line)


def stiffness_ratio(st: Structure, elements=(6, 40)) -> float:
    """(T_Euler-Bernoulli / T)^2 of the first free-free bending mode of the continuum."""
    K, M, _, _, _ = assemble(st, *elements)
    return float((st.euler_bernoulli(GX)["free_period"] * frequencies(K, M, 4)[3]) ** 2)


def report(st, K, M, f, xy, nx) -> list[str]:
    eb = st.euler_bernoulli(GX)
    ff = frequencies(K, M, 4)          # three rigid-body modes, then the first bending mode
    free = np.flatnonzero(np.repeat(xy[:, 1] > 0.0, 2))
    u = np.zeros(len(f))
    u[free] = np.linalg.solve(K[np.ix_(free, free)], f[free])
    tip = u[2 * (len(xy) - nx + nx // 2)]
    fc = frequencies(K[np.ix_(free, free)], M[np.ix_(free, free)], 1)
    return [f"{st.name}: free-free first bending mode {ff[3]:.3f} Hz, period {1 / ff[3]:.5f} s; "
            f"Euler-Bernoulli {eb['free_period']:.5f} s; stiffness ratio (T_EB/T)^2 = "
            f"{(eb['free_period'] * ff[3]) ** 2:.3f}",
            f"{st.name}: clamped base, body force {GX:g} m s-2: static tip deflection "
            f"{1e3 * tip:.3f} mm = {tip / eb['static']:.3f} x Euler-Bernoulli "
            f"({1e3 * eb['static']:.3f} mm)",
            f"{st.name}: clamped-free first frequency {fc[0]:.3f} Hz (Euler-Bernoulli "
            f"{1 / eb['clamped_period']:.3f} Hz)"]


if __name__ == "__main__":
    main()
