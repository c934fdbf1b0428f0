#!/usr/bin/env python3
"""Bending stiffness of the SPH elastic solid: the elastic plate of paper 3.3 (or the gate of 3.2)
as a cantilever and as a free-free beam, against beam theory and the finite-element continuum.

    python docs/validation/cantilever.py [--dx 0.002 0.001] [--t-end 1.0] [--kgc 0.7 0.05]
    python docs/validation/cantilever.py --free [--dx 0.002 0.001]
    python docs/validation/cantilever.py --solid tl [--free] [--hourglass 0 30] --kgc 0
    python docs/validation/cantilever.py --structure gate --free --solid tl --dx 0.001 0.0005
    python docs/validation/cantilever.py --structure gate --vibrate --dx 0.001 0.0005 0.00025
    python docs/validation/cantilever.py --structure gate --vibrate --dx 0.0005 --without artificial_stress

``--structure``: ``plate`` (0.012 m x 0.08 m, rho0 = 2500, K = 0.33e6 Pa, G = 0.5e6 Pa, i.e.
E = 1e6, nu = 0; default) or ``gate`` (0.005 m x 0.079 m, rho0 = 1100, K = 2e7 Pa,
G = 4.27e6 Pa: E = 11.96 MPa, nu = 0.40); docs/validation/structures.py. Theory uses the
plane-strain bending modulus E / (1 - nu^2).

``--solid tl``: the total-Lagrangian solid (term ``total_lagrangian``, not in the paper) instead
of the paper's updated-Lagrangian one; ``--hourglass``: its hourglass control coefficients.

``--free``: the structure without clamp or load, started in its first free-free bending mode
(Euler-Bernoulli shape, beta L = 4.730, tip speed 0.05 m/s) and run for 6 periods; the period
of the tip motion (least-squares sine fit) against 2 pi / (beta^2 sqrt(EI / (rho A))) gives the
stiffness ratio (T_theory/T)^2 without any clamp effect. Euler-Bernoulli neglects shear and
rotary inertia: the continuum values (plane-strain finite elements, plate_fem.py) are 0.874 for
the plate (L/t = 6.7) and 0.969 for the gate (L/t = 15.8), the targets of a converged SPH solid.

``--vibrate``: clamped at its base (``--clamp-rows`` fixed rows below y = 0, default 3), no load,
started in its first clamped-free bending mode (Euler-Bernoulli shape, beta L = 1.8751, tip speed
0.02 m/s: a tip amplitude of about 1/15 of the thickness for the gate) and run for
``--periods`` periods (default 3); the period of the tip motion (least-squares sine fit) and its
amplitude against Euler-Bernoulli's (the continuum: 1.001 x for the gate's period, 1.014 x for
the plate's, plate_fem.py). ``--without TERM`` drops solid terms (artificial_stress,
artificial_viscosity, ...) for the ablation of docs/validation.md; ``--control ALPHA`` adds the
term hourglass_control to the paper's solid.

Default: clamped at its base (3 fixed rows below y = 0) and loaded from t = 0 by a uniform
lateral body force gx = 10 m s-2 (the solid terms of the configs, no fluid). Euler-Bernoulli:
static tip deflection q L^4 / (8 E I), q = rho t gx; first period 2 pi / (1.875^2 sqrt(EI/(rho A
L^4))); a suddenly applied load gives an undamped first peak of twice the static value at half a
period. Printed: the first peak and its time, and the mean tip deflection over [0.4 s, t_end]
(the static deflection, whatever the damping), each against beam theory; the continuum (rigid
base, plate_fem.py) gives 1.018 x (plate) and 0.996 x (gate) the Euler-Bernoulli deflection.

The SPH time step is the config's at its resolution (plate 5e-6 s at 2 mm, gate 2.5e-6 s at
1 mm), scaled with dx.
"""

from __future__ import annotations

import argparse

import sys
from pathlib import Path

import numpy as np

import hydrosph
from hydrosph.plugins.cases.tanks import block
from hydrosph.plugins.total_lagrangian import TotalLagrangianParams

sys.path.insert(0, str(Path(__file__).resolve().parent))
from structures import STRUCTURES, Structure  # noqa: E402

GX = 10.0            # lateral body force of the clamped test [m s-2]
PERIODS = 6.0        # free-free run length in periods of the Euler-Bernoulli first mode
HOURGLASS = TotalLagrangianParams().hourglass     # the term's default alpha


def solid_terms(solid: str, min_det: float | None, hourglass: float = HOURGLASS,
                without: tuple[str, ...] = (), control: float | None = None) -> dict:
    """The solid terms of configs/elastic_plate_impact.yaml (``ul``: the paper's updated-
    Lagrangian solid) or of configs/elastic_plate_impact_tl.yaml (``tl``: total-Lagrangian),
    less the terms named in ``without``; ``control``: the paper's solid with the term
    hourglass_control at this alpha."""
    common = {"eos": {}, "continuity": {}, "artificial_viscosity": {"alpha": 1.0, "beta": 1.0}}
    if solid == "tl":
        terms = dict(common, total_lagrangian={"hourglass": hourglass})
    else:
        terms = dict(common, kgc={} if min_det is None else {"min_determinant": min_det},
                     momentum={}, velocity_gradient={}, jaumann={},
                     artificial_stress={"e": 0.3, "q": 4.0})
        if control is not None:
            terms["hourglass_control"] = {"hourglass": control}
    unknown = sorted(set(without) - set(terms))
    if unknown:
        raise ValueError(f"--without {' '.join(unknown)}: not a term of the {solid} solid "
                         f"(its terms: {', '.join(sorted(terms))})")
    return {k: v for k, v in terms.items() if k not in without}


def _config(s: Structure, dx: float, t_end: float, probe_every: float, terms: dict,
            threads: int | None) -> hydrosph.Config:
    return hydrosph.load_config({
        "dx": dx, "threads": threads,
        "materials": {s.name: {"type": "elastic_solid", "density": s.density,
                               "bulk_modulus": s.bulk, "shear_modulus": s.shear}},
        "time": {"dt": s.dt * dx / s.dx_full, "t_end": t_end},
        "output": {"every": t_end, "probe_every": probe_every},
        "probes": {"tip": {"body": s.name, "near": [0.0, s.length]}}, "terms": terms})


def run(s: Structure, dx: float, t_end: float, min_det: float | None, threads: int | None,
        solid: str = "ul", hourglass: float = HOURGLASS):
    """Clamped (3 fixed rows below y = 0), lateral body force GX from t = 0: tip x(t)."""
    x = block(-s.thickness / 2, s.thickness / 2, -3 * dx, s.length, dx)
    terms = dict(solid_terms(solid, min_det, hourglass), gravity={"gx": GX, "gy": 0.0})
    ds = hydrosph.run(_config(s, dx, t_end, 1e-3, terms, threads),
                      bodies=[hydrosph.Body(s.name, s.name, x, fixed=x[:, 1] < 0)], progress=False)
    d = ds.probe_displacement.sel(probe="tip", space="x").values
    return ds.probe_time.values, d, int(ds.sizes["particle"]), float(ds.attrs["wall_time_s"])


def free_free(s: Structure, dx: float, min_det: float, threads: int | None,
              solid: str = "ul", hourglass: float = HOURGLASS) -> tuple[float, float]:
    """Free-free first bending mode: (Euler-Bernoulli period, measured period)."""
    x = block(-s.thickness / 2, s.thickness / 2, 0.0, s.length, dx)
    beta, sigma = 4.730 / s.length, 0.9825
    y = x[:, 1]
    shape = (np.cosh(beta * y) + np.cos(beta * y)
             - sigma * (np.sinh(beta * y) + np.sin(beta * y)))
    v = np.zeros_like(x)
    v[:, 0] = 0.05 * shape / np.abs(shape).max()
    period = s.euler_bernoulli(GX)["free_period"]
    cfg = _config(s, dx, PERIODS * period, period / 250, solid_terms(solid, min_det, hourglass),
                  threads)
    ds = hydrosph.run(cfg, bodies=[hydrosph.Body(s.name, s.name, x, v)], progress=False)
    d = ds.probe_displacement.sel(probe="tip", space="x").values
    t = ds.probe_time.values
    d = d - np.polyval(np.polyfit(t, d, 1), t)          # remove the drift of the free body
    return period, 1.0 / fitted_frequency(t, d, 1.0 / period)


def clamped_mode(s: Structure, y: np.ndarray) -> np.ndarray:
    """Euler-Bernoulli's first clamped-free mode shape at heights y (0 at the clamp, 1 at the
    tip; 0 below the clamp)."""
    beta_l, sigma = 1.8751, 0.7341
    shape = lambda b: np.cosh(b) - np.cos(b) - sigma * (np.sinh(b) - np.sin(b))
    return shape(beta_l * np.clip(y, 0.0, None) / s.length) / shape(beta_l)


TIP_SPEED = 0.02     # initial tip speed of --vibrate [m s-1]


def vibration(s: Structure, dx: float, min_det: float, threads: int | None, solid: str = "ul",
              hourglass: float = HOURGLASS, without: tuple[str, ...] = (),
              periods: float = 3.0, clamp_rows: int = 3,
              control: float | None = None) -> dict[str, float]:
    """Clamped (``clamp_rows`` fixed rows below y = 0), started in the first clamped-free mode:
    the fitted period and amplitude of the tip, and Euler-Bernoulli's."""
    x = block(-s.thickness / 2, s.thickness / 2, -clamp_rows * dx, s.length, dx)
    v = np.zeros_like(x)
    v[:, 0] = TIP_SPEED * clamped_mode(s, x[:, 1])
    period = s.euler_bernoulli(GX)["clamped_period"]
    cfg = _config(s, dx, periods * period, period / 250,
                  solid_terms(solid, min_det, hourglass, without, control), threads)
    ds = hydrosph.run(cfg, bodies=[hydrosph.Body(s.name, s.name, x, v, fixed=x[:, 1] < 0)],
                      progress=False)
    d = ds.probe_displacement.sel(probe="tip", space="x").values
    t = ds.probe_time.values
    f = fitted_frequency(t, d, 1.0 / period)
    amplitude = _sine_fit(t, d, f)[0]
    return {"period": 1.0 / f, "theory": period, "amplitude": amplitude,
            "theory_amplitude": TIP_SPEED * period / (2 * np.pi),
            "particles": int(ds.sizes["particle"]), "wall": float(ds.attrs["wall_time_s"])}


def _sine_fit(t: np.ndarray, d: np.ndarray, f: float) -> tuple[float, float]:
    """The least-squares a sin(2 pi f t) + b cos(2 pi f t) through d: (amplitude, residual)."""
    basis = np.column_stack([np.sin(2 * np.pi * f * t), np.cos(2 * np.pi * f * t)])
    coef = np.linalg.lstsq(basis, d, rcond=None)[0]
    return float(np.hypot(*coef)), float(((basis @ coef - d) ** 2).sum())


def fitted_frequency(t: np.ndarray, d: np.ndarray, guess: float) -> float:
    """The frequency of the sine a sin(2 pi f t) + b cos(2 pi f t) closest to d in least
    squares, scanned over [0.5, 1.5] x guess (robust to the higher modes that make zero
    crossings jitter: over 2 periods they moved the stiffness ratio by up to 0.1)."""
    freqs = np.linspace(0.5 * guess, 1.5 * guess, 2001)
    residual = [_sine_fit(t, d, f)[1] for f in freqs]
    k = int(np.argmin(residual))
    if 0 < k < len(freqs) - 1:                           # parabola through the best three
        r0, r1, r2 = residual[k - 1:k + 2]
        denom = r0 - 2 * r1 + r2
        if denom > 0:
            return float(freqs[k] + 0.5 * (r0 - r2) / denom * (freqs[1] - freqs[0]))
    return float(freqs[k])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument("--structure", choices=sorted(STRUCTURES), default="plate")
    ap.add_argument("--dx", type=float, nargs="+", default=None,
                    help="resolutions [m] (default: the config's and half of it)")
    ap.add_argument("--kgc", type=float, nargs="+", default=[0.7, 0.05],
                    help="KGC min_determinant values to compare (0.7 = the configs' default)")
    ap.add_argument("--t-end", type=float, default=1.0)
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--free", action="store_true", help="free-free vibration instead")
    ap.add_argument("--vibrate", action="store_true",
                    help="clamped free vibration in the first mode instead")
    ap.add_argument("--periods", type=float, default=3.0, help="--vibrate: periods to run")
    ap.add_argument("--clamp-rows", type=int, default=3, help="--vibrate: fixed rows")
    ap.add_argument("--without", nargs="+", default=[], metavar="TERM",
                    help="--vibrate: run without these solid terms (ablation)")
    ap.add_argument("--control", type=float, default=None, metavar="ALPHA",
                    help="--vibrate: the paper's solid with hourglass_control at this alpha")
    ap.add_argument("--solid", choices=("ul", "tl"), default="ul",
                    help="ul: the paper's updated-Lagrangian solid (Eq 5-7, 12); tl: the "
                    "total-Lagrangian solid (term total_lagrangian; --kgc is then ignored)")
    ap.add_argument("--hourglass", type=float, nargs="+", default=[HOURGLASS],
                    help="hourglass control coefficients of the total-Lagrangian solid to "
                    "compare (total_lagrangian.hourglass; --solid tl only)")
    a = ap.parse_args()
    try:
        solid_terms(a.solid, None, without=tuple(a.without), control=a.control)
    except ValueError as exc:
        ap.error(str(exc))                               # one line, exit 2
    s = STRUCTURES[a.structure]
    dxs = a.dx or [s.dx_full, s.dx_full / 2]
    if a.solid == "tl":
        cases = [(md, hg) for md in a.kgc[:1] for hg in a.hourglass]
    else:
        cases = [(md, 0.0) for md in a.kgc]
    if a.vibrate:
        _table(["solid", "structure", "dx [mm]", "particles across", "KGC min_det", "hourglass",
                "without", "clamp rows", "period [s] (x theory)",
                "tip amplitude [mm] (x theory)", "wall [s]"], _vibrate_rows(a, s, dxs, cases))
    elif a.free:
        _table(["structure", "dx [mm]", "particles across", "KGC min_det", "hourglass",
                "period [s]", "theory [s]", "stiffness ratio"], _free_rows(a, s, dxs, cases))
    else:
        eb = s.euler_bernoulli(GX)
        print(f"beam theory: static tip deflection {1e3 * eb['static']:.2f} mm, first period "
              f"{eb['clamped_period']:.3f} s, undamped first peak {2e3 * eb['static']:.2f} mm at "
              f"{eb['clamped_period'] / 2:.3f} s")
        _table(["structure", "dx [mm]", "particles across", "KGC min_det", "hourglass",
                "first peak [mm] (x theory)", "at [s]",
                "mean over [0.4 s, t_end] [mm] (x static)", "wall [s]"],
               _loaded_rows(a, s, dxs, cases, eb))


def _table(header: list[str], rows) -> None:
    """A markdown table, each row printed as soon as its run is done."""
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for row in rows:
        print("| " + " | ".join(row) + " |", flush=True)


def _vibrate_rows(a, s: Structure, dxs, cases):
    for dx in dxs:
        for md, hg in cases:
            r = vibration(s, dx, md, a.threads, a.solid, hg, tuple(a.without), a.periods,
                          a.clamp_rows, a.control)
            solid = a.solid if a.control is None else f"ul + hourglass_control {a.control:g}"
            yield [solid, s.name, f"{1e3 * dx:g}", f"{round(s.thickness / dx)}", f"{md:g}",
                   f"{hg:g}", " ".join(a.without) or "-", f"{a.clamp_rows}",
                   f"{r['period']:.5f} ({r['period'] / r['theory']:.3f})",
                   f"{1e3 * r['amplitude']:.4f} ({r['amplitude'] / r['theory_amplitude']:.3f})",
                   f"{r['wall']:.0f}"]


def _free_rows(a, s: Structure, dxs, cases):
    for dx in dxs:
        for md, hg in cases:
            theory, period = free_free(s, dx, md, a.threads, a.solid, hg)
            yield [s.name, f"{1e3 * dx:g}", f"{round(s.thickness / dx)}", f"{md:g}", f"{hg:g}",
                   f"{period:.5f}", f"{theory:.5f}", f"{(theory / period) ** 2:.3f}"]


def _loaded_rows(a, s: Structure, dxs, cases, eb):
    static, period = eb["static"], eb["clamped_period"]
    for dx in dxs:
        for md, hg in cases:
            t, d, n, wall = run(s, dx, a.t_end, md, a.threads, a.solid, hg)
            first = t < 0.75 * period
            k = int(np.argmax(np.where(first, d, -np.inf)))
            late = t >= 0.4
            mean = f"{1e3 * d[late].mean():.2f} ({d[late].mean() / static:.2f})" if late.any() else "-"
            yield [s.name, f"{1e3 * dx:g}", f"{round(s.thickness / dx)}", f"{md:g}", f"{hg:g}",
                   f"{1e3 * d[k]:.2f} ({d[k] / (2 * static):.2f})", f"{t[k]:.3f}", mean,
                   f"{wall:.0f}"]

if __name__ == "__main__":
    main()
