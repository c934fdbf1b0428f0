"""A hand-written, fully fused version of the paper plan's interaction pass.

Used by bench_rings.py --handfused to measure what composing terms costs: the generated pass
(five plugin bodies called from one loop) against this loop, written by hand with the same
formulas and the same gradient choices (forces with the plain gradient; continuity, Eq 31, and
the velocity gradient with the KGC-corrected one).
"""

import math

import numba
import numpy as np
from numba import prange

_CS = 10.0 / (7.0 * math.pi)


@numba.njit(parallel=True, fastmath=False, error_model="numpy", cache=True)
def interaction(start, nbr, h, r2max, x, v, m, rho, p, tau, c0, L, R, mat, alpha, beta, eta2,
                inv_wdx, q, a, drho, grad_v):
    n = start.shape[0] - 1
    s = _CS / (h * h * h)
    for i in prange(n):
        xi, yi = x[i, 0], x[i, 1]
        l00, l01, l10, l11 = L[i, 0], L[i, 1], L[i, 2], L[i, 3]
        ri2 = 1.0 / (rho[i] * rho[i])
        sxi, sxyi, syi = (tau[i, 0] - p[i]) * ri2, tau[i, 1] * ri2, (tau[i, 2] - p[i]) * ri2
        ax = ay = dr = 0.0
        g00 = g01 = g10 = g11 = 0.0
        for kk in range(start[i], start[i + 1]):
            j = nbr[kk]
            xij = xi - x[j, 0]
            yij = yi - x[j, 1]
            r2 = xij * xij + yij * yij
            if r2 >= r2max or r2 == 0.0:
                continue
            r = math.sqrt(r2)
            qq = r / h
            if qq < 1.0:
                w = s * h * (1.0 - 1.5 * qq * qq + 0.75 * qq * qq * qq)
                dw = s * (-3.0 * qq + 2.25 * qq * qq)
            else:
                t = 2.0 - qq
                w = s * h * 0.25 * t * t * t
                dw = -0.75 * s * t * t
            dw /= r
            gx0 = dw * xij
            gy0 = dw * yij
            gx = l00 * gx0 + l01 * gy0
            gy = l10 * gx0 + l11 * gy0
            mj = m[j]
            rj2 = 1.0 / (rho[j] * rho[j])
            sxx = sxi + (tau[j, 0] - p[j]) * rj2
            sxy = sxyi + tau[j, 1] * rj2
            syy = syi + (tau[j, 2] - p[j]) * rj2
            vx = v[i, 0] - v[j, 0]
            vy = v[i, 1] - v[j, 1]
            # artificial stress (Eq 19)
            fq = (w * inv_wdx) ** q
            sxx += fq * (R[i, 0] + R[j, 0])
            sxy += fq * (R[i, 1] + R[j, 1])
            syy += fq * (R[i, 2] + R[j, 2])
            # artificial viscosity (Eq 18)
            vr = vx * xij + vy * yij
            if vr < 0.0:
                phi = h * vr / (r2 + eta2)
                pi = (-alpha * 0.5 * (c0[i] + c0[j]) * phi + beta * phi * phi) / (0.5 * (rho[i] + rho[j]))
                sxx -= pi
                syy -= pi
            ax += mj * (sxx * gx0 + sxy * gy0)
            ay += mj * (sxy * gx0 + syy * gy0)
            d = mj * (vx * gx + vy * gy)
            if mat[i] != mat[j]:
                d *= rho[i] / rho[j]
            dr += d
            vj = mj / rho[j]
            g00 -= vx * vj * gx
            g01 -= vx * vj * gy
            g10 -= vy * vj * gx
            g11 -= vy * vj * gy
        a[i, 0] += ax
        a[i, 1] += ay
        drho[i] += dr
        grad_v[i, 0] = g00
        grad_v[i, 1] = g01
        grad_v[i, 2] = g10
        grad_v[i, 3] = g11


def run_interaction(sim) -> None:
    f = sim.store.arrays
    av = sim.config.terms.artificial_viscosity
    ast = sim.config.terms.artificial_stress
    wdx = sim.kernel.w(sim.dx, sim.h)
    interaction(sim.nl.start, sim.nl.nbr, sim.h, (2.0 * sim.h) ** 2, f["x"], f["v"], f["m"],
                f["rho"], f["p"], f["tau"], f["c0"], f["L"], f["R"], f["mat"], av.alpha, av.beta,
                (av.eta * sim.h) ** 2, 1.0 / wdx, ast.q, f["a"], f["drho"], f["grad_v"])

