#!/usr/bin/env python3
"""The dam break of configs/dam_break.yaml with and without density diffusion (issue 14): what
the delta-SPH term (``density_diffusion``, docs/physics.md) does to a violent free-surface flow.

    hydrosph run configs/dam_break.yaml --set time.t_end=0.5 -o dam.nc
    hydrosph run configs/dam_break.yaml --set time.t_end=0.5 \\
        --set terms.density_diffusion.enabled=true -o dam_dd.nc
    python docs/validation/dam_break.py dam.nc dam_dd.nc --label "no diffusion" "delta-SPH"

Printed per run, from its frames (every 0.02 s): the surge front (the largest x of the water
touching the floor, y < 2 dx) at 0.1 s and 0.2 s against the column's width a (the run's
``case.water_width``, 0.146 m; front x / a), the time the front reaches the right wall (first frame with water within 2 dx of it),
the RMS pressure noise of the water (p minus the least-squares plane of its neighbours'
pressures, `compare`'s measure; median over the frames from 0.04 s), the pressure of the water
next to the left wall's foot against rho0 g times the water depth there (gauge ``left``) at the
last frame, when the flow at the left wall has slowed to a drain, and the mean relative
density of the water, first and last frame (continuity with Eq 8: a drift is lost or gained
volume). Nothing of it is tuned; the reference is the run without diffusion and the
hydrostatic pressure.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

import hydrosph
from hydrosph.errors import HydrosphError, InputError
from hydrosph.validation import _pressure_noise, _stored_config


def front(x: np.ndarray, dx: float) -> float:
    """The largest x of the water within 2 dx of the floor (the surge's toe) [m]."""
    low = x[:, 1] < 2 * dx
    return float(x[low, 0].max()) if low.any() else float("nan")


def measures(path: str) -> dict[str, float]:
    with hydrosph.open_run(path, load=True) as ds:
        return _measures(ds)


def _measures(ds) -> dict[str, float]:
    cfg = _stored_config(ds)
    if (cfg.get("case") or {}).get("type") != "dam_break":
        raise InputError(f"{ds.encoding.get('source', 'the run')}: not a dam break (case.type "
                         f"{(cfg.get('case') or {}).get('type')!r}); give outputs of "
                         f"configs/dam_break.yaml")
    width = float(cfg["case"]["water_width"])                        # a, the column's width
    g = abs(float((cfg.get("terms", {}).get("gravity") or {}).get("gy", -9.81)))
    dx = float(ds.attrs["dx"])
    phase = ds.phase.values.astype(str)
    water = phase == "fluid"
    t = ds.time.values
    x = ds.position.values[:, water]
    p = ds.pressure.values[:, water]
    rho = ds.density.values[:, water]
    rho0 = ds.rho0.values[water]
    walls = ds.position.values[0][phase == "wall"]
    # the inner face of the right wall: the innermost wall particles right of the column and
    # above the floor, less half a spacing
    side = (walls[:, 0] > x[0][:, 0].max()) & (walls[:, 1] > x[0][:, 1].max() / 4)
    x_right = float(walls[side, 0].min()) - 0.5 * dx
    support = 2.0 * float(ds.attrs.get("h", 1.3 * dx))
    fronts = np.array([front(xf, dx) for xf in x])
    hit = np.flatnonzero(fronts >= x_right - 2 * dx)
    noise = [float(np.sqrt(np.nanmean(_pressure_noise(x[f], p[f], support) ** 2)))
             for f in range(len(t)) if t[f] >= 0.04]
    last = len(t) - 1
    foot = np.flatnonzero((x[last][:, 0] < 3 * dx) & (x[last][:, 1] < 3 * dx))
    level = float(ds.gauge_level.sel(gauge="left").values[-1]) if "left" in ds.gauge.values else np.nan
    depth = level - x[last][foot, 1].mean() if foot.size else np.nan
    p_foot = float(np.median(p[last][foot])) if foot.size else np.nan
    rel = rho / rho0 - 1.0
    return {"front_0.1": float(np.interp(0.1, t, fronts)) / width,
            "front_0.2": float(np.interp(0.2, t, fronts)) / width,
            "t_wall": float(t[hit[0]]) if hit.size else np.nan,
            "noise": float(np.median(noise)), "noise_max": float(np.max(noise)),
            "p_foot": p_foot, "p_hydro": float(rho0.mean()) * g * depth, "t_last": float(t[last]),
            "rho_first": float(rel[0].mean()), "rho_last": float(rel[last].mean()),
            "wall": float(ds.attrs.get("wall_time_s", np.nan)),
            "steps": int(ds.attrs.get("steps", 0))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--label", nargs="+")
    a = ap.parse_args()
    labels = a.label or a.runs
    try:
        rows = [(label, measures(path)) for path, label in zip(a.runs, labels)]
    except HydrosphError as exc:
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(2)
    print("| run | front x/a at 0.1 s, 0.2 s | front at the right wall [s] | pressure noise, median "
          "(max) [Pa] | p at the left wall's foot / rho0 g depth (t [s]) | mean rho/rho0 - 1, "
          "first -> last | wall [s] (steps) |")
    print("|---|---|---|---|---|---|---|")
    for label, m in rows:
        print(f"| {label} | {m['front_0.1']:.3f}, {m['front_0.2']:.3f} | {m['t_wall']:.2f} | "
              f"{m['noise']:.0f} ({m['noise_max']:.0f}) | {m['p_foot'] / m['p_hydro']:.3f} "
              f"({m['t_last']:.2f}) | {1e3 * m['rho_first']:+.2f} ‰ -> {1e3 * m['rho_last']:+.2f} ‰ "
              f"| {m['wall']:.0f} ({m['steps']}) |")


if __name__ == "__main__":
    main()
