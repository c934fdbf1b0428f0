#!/usr/bin/env python3
"""Bending stiffness of the SPH elastic solid: the elastic plate of paper 3.3 as a cantilever.

    python docs/validation/cantilever.py [--dx 0.002 0.001] [--t-end 1.0] [--kgc 0.7 0.05]
    python docs/validation/cantilever.py --free [--dx 0.002 0.001]
    python docs/validation/cantilever.py --solid tl [--free] [--dx 0.002 0.001] --kgc 0

``--solid tl``: the total-Lagrangian solid (term ``total_lagrangian``, not in the paper) instead
of the paper's updated-Lagrangian one.

``--free``: the same plate without clamp or load, started in its first free-free bending mode
(Euler-Bernoulli shape, beta L = 4.730, tip speed 0.05 m/s) and run for 6 periods; the period
of the tip motion (least-squares sine fit) against 2 pi / (beta^2 sqrt(EI / (rho A))) = 0.0259 s
gives the stiffness ratio (T_theory/T)^2 without any clamp effect. Euler-Bernoulli neglects
shear and rotary inertia: the continuum value for so stocky a plate (L/t = 6.7) is 0.874
(plane-strain finite elements, docs/validation/plate_fem.py), the target of a converged SPH
plate.

The plate (0.012 m x 0.08 m, rho0 = 2500, K = 0.33e6 Pa, G = 0.5e6 Pa, i.e. E = 1e6, nu = 0) is
clamped at its base (3 fixed rows) and loaded from t = 0 by a uniform lateral body force
gx = 10 m s-2 (the solid terms of configs/elastic_plate_impact.yaml, no fluid). Euler-Bernoulli:
static tip deflection q L^4 / (8 E I), q = rho t gx; first period 2 pi / (1.875^2 sqrt(EI/(rho A
L^4))) = 0.165 s; a suddenly applied load gives an undamped first peak of twice the static value
at half a period. Printed: the first peak and its time, and the mean tip deflection over
[0.4 s, t_end] (the static deflection, whatever the damping), each against beam theory; the
continuum (plane-strain finite elements with a rigid base, docs/validation/plate_fem.py) gives
1.018 x the Euler-Bernoulli static deflection (shear).
"""

from __future__ import annotations

import argparse

import numpy as np

import hydrosph
from hydrosph.plugins.cases.tanks import block

L, T, E, RHO, GX = 0.08, 0.012, 1.0e6, 2500.0, 10.0
PERIODS = 6.0        # free-free run length in periods of the Euler-Bernoulli first mode


def solid_terms(solid: str, min_det: float | None, hourglass: float = 30.0) -> dict:
    """The solid terms of configs/elastic_plate_impact.yaml (``ul``: the paper's updated-
    Lagrangian solid) or of configs/elastic_plate_impact_tl.yaml (``tl``: total-Lagrangian)."""
    common = {"eos": {}, "continuity": {}, "artificial_viscosity": {"alpha": 1.0, "beta": 1.0}}
    if solid == "tl":
        return dict(common, total_lagrangian={"hourglass": hourglass})
    return dict(common, kgc={} if min_det is None else {"min_determinant": min_det},
                momentum={}, velocity_gradient={}, jaumann={},
                artificial_stress={"e": 0.3, "q": 4.0})


def run(dx: float, t_end: float, min_det: float | None, threads: int | None, solid: str = "ul",
        hourglass: float = 30.0):
    plate = block(-T / 2, T / 2, -3 * dx, L, dx)
    terms = dict(solid_terms(solid, min_det, hourglass), gravity={"gx": GX, "gy": 0.0})
    cfg = hydrosph.load_config({
        "dx": dx, "threads": threads,
        "materials": {"plate": {"type": "elastic_solid", "density": RHO, "bulk_modulus": 0.33e6,
                                "shear_modulus": 0.5e6}},
        "time": {"dt": 5e-6, "t_end": t_end}, "output": {"every": t_end, "probe_every": 1e-3},
        "probes": {"tip": {"body": "plate", "near": [0.0, L]}}, "terms": terms})
    ds = hydrosph.run(cfg, bodies=[hydrosph.Body("plate", "plate", plate,
                                                 fixed=plate[:, 1] < 0)], progress=False)
    d = ds.probe_displacement.sel(probe="tip", space="x").values
    return ds.probe_time.values, d, int(ds.sizes["particle"]), float(ds.attrs["wall_time_s"])


def free_free(dx: float, min_det: float, threads: int | None,
              solid: str = "ul", hourglass: float = 30.0) -> tuple[float, float]:
    x = block(-T / 2, T / 2, 0.0, L, dx)
    beta, sigma = 4.730 / L, 0.9825
    y = x[:, 1]
    shape = (np.cosh(beta * y) + np.cos(beta * y)
             - sigma * (np.sinh(beta * y) + np.sin(beta * y)))
    v = np.zeros_like(x)
    v[:, 0] = 0.05 * shape / np.abs(shape).max()
    inertia = T ** 3 / 12
    period = 2 * np.pi / (beta ** 2 * np.sqrt(E * inertia / (RHO * T)))
    cfg = hydrosph.load_config({
        "dx": dx, "threads": threads,
        "materials": {"plate": {"type": "elastic_solid", "density": RHO, "bulk_modulus": 0.33e6,
                                "shear_modulus": 0.5e6}},
        "time": {"dt": 5e-6, "t_end": PERIODS * period},
        "output": {"every": PERIODS * period, "probe_every": 1e-4},
        "probes": {"tip": {"body": "plate", "near": [0.0, L]}},
        "terms": solid_terms(solid, min_det, hourglass)})
    ds = hydrosph.run(cfg, bodies=[hydrosph.Body("plate", "plate", x, v)], progress=False)
    d = ds.probe_displacement.sel(probe="tip", space="x").values
    t = ds.probe_time.values
    d = d - np.polyval(np.polyfit(t, d, 1), t)          # remove the drift of the free body
    return period, 1.0 / fitted_frequency(t, d, 1.0 / period)


def fitted_frequency(t: np.ndarray, d: np.ndarray, guess: float) -> float:
    """The frequency of the sine a sin(2 pi f t) + b cos(2 pi f t) closest to d in least
    squares, scanned over [0.5, 1.5] x guess (robust to the higher modes that make zero
    crossings jitter: over 2 periods they moved the stiffness ratio by up to 0.1)."""
    freqs = np.linspace(0.5 * guess, 1.5 * guess, 2001)
    residual = []
    for f in freqs:
        basis = np.column_stack([np.sin(2 * np.pi * f * t), np.cos(2 * np.pi * f * t)])
        coef = np.linalg.lstsq(basis, d, rcond=None)[0]
        residual.append(float(((basis @ coef - d) ** 2).sum()))
    k = int(np.argmin(residual))
    if 0 < k < len(freqs) - 1:                           # parabola through the best three
        r0, r1, r2 = residual[k - 1:k + 2]
        denom = r0 - 2 * r1 + r2
        if denom > 0:
            return float(freqs[k] + 0.5 * (r0 - r2) / denom * (freqs[1] - freqs[0]))
    return float(freqs[k])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dx", type=float, nargs="+", default=[0.002, 0.001])
    ap.add_argument("--kgc", type=float, nargs="+", default=[0.7, 0.05],
                    help="KGC min_determinant values to compare (0.7 = the configs' default)")
    ap.add_argument("--t-end", type=float, default=1.0)
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--free", action="store_true", help="free-free vibration instead")
    ap.add_argument("--solid", choices=("ul", "tl"), default="ul",
                    help="ul: the paper's updated-Lagrangian solid (Eq 5-7, 12); tl: the "
                    "total-Lagrangian solid (term total_lagrangian; --kgc is then ignored)")
    ap.add_argument("--hourglass", type=float, nargs="+", default=[30.0],
                    help="hourglass control coefficients of the total-Lagrangian solid to "
                    "compare (total_lagrangian.hourglass; --solid tl only)")
    a = ap.parse_args()
    if a.solid == "tl":
        cases = [(md, hg) for md in a.kgc[:1] for hg in a.hourglass]
    else:
        cases = [(md, 0.0) for md in a.kgc]
    if a.free:
        print("| dx [mm] | particles across | KGC min_det | hourglass | period [s] | theory [s] | "
              "stiffness ratio |")
        print("|---|---|---|---|---|---|---|")
        for dx in a.dx:
            for md, hg in cases:
                theory, period = free_free(dx, md, a.threads, a.solid, hg)
                print(f"| {1e3 * dx:g} | {round(T / dx)} | {md:g} | {hg:g} | {period:.4f} | "
                      f"{theory:.4f} | {(theory / period) ** 2:.3f} |", flush=True)
        return
    inertia = T ** 3 / 12
    static = RHO * T * GX * L ** 4 / (8 * E * inertia)
    period = 2 * np.pi / (1.875 ** 2 * np.sqrt(E * inertia / (RHO * T * L ** 4)))
    print(f"beam theory: static tip deflection {1e3 * static:.2f} mm, first period {period:.3f} s, "
          f"undamped first peak {2e3 * static:.2f} mm at {period / 2:.3f} s")
    print("| dx [mm] | particles across | KGC min_det | hourglass | first peak [mm] (x theory) | "
          "at [s] | mean over [0.4 s, t_end] [mm] (x static) | wall [s] |")
    print("|---|---|---|---|---|---|---|---|")
    for dx in a.dx:
        for md, hg in cases:
            t, d, n, wall = run(dx, a.t_end, md, a.threads, a.solid, hg)
            first = t < 0.75 * period
            k = int(np.argmax(np.where(first, d, -np.inf)))
            late = t >= 0.4
            mean = f"{1e3 * d[late].mean():.2f} ({d[late].mean() / static:.2f})" if late.any() else "-"
            print(f"| {1e3 * dx:g} | {round(T / dx)} | {md:g} | {hg:g} | {1e3 * d[k]:.2f} "
                  f"({d[k] / (2 * static):.2f}) | {t[k]:.3f} | {mean} | {wall:.0f} |", flush=True)


if __name__ == "__main__":
    main()
