#!/usr/bin/env python3
"""Cost per particle-step against the particle count: one case at several resolutions.

    python benchmarks/bench_scaling.py                         # dam break, 12k-160k particles
    python benchmarks/bench_scaling.py --config configs/rubber_rings.yaml --dx 1e-3 5e-4 3.5e-4 2.5e-4
    python benchmarks/bench_scaling.py --json

For each dx: set-up (excluded), one evaluation (excluded), then steps for about ``--seconds``
of wall time from t = 0 (no output); prints particles, steps, particle-steps per second and
nanoseconds per particle-step, the time per stage, and at the end the ratio of the largest to
the smallest cost per particle-step (the target of issue 13: within 1.2x).
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def measure(config: Path, dx: float, seconds: float, threads: int | None) -> dict:
    import hydrosph
    from hydrosph.simulation import Simulation

    over = [f"dx={dx}"] + ([f"threads={threads}"] if threads else [])
    cfg = hydrosph.load_config(config, overrides=over)
    sim = Simulation(cfg)
    sim.evaluate()
    dt = cfg.step_dt() or sim.stable_dt()
    sim.step(dt)  # first step: any lazy set-up
    for k in sim.timings:
        sim.timings[k] = 0.0
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds or steps < 20:
        sim.step(dt)
        steps += 1
    wall = time.perf_counter() - t0
    rate = sim.n * steps / wall
    return {"dx": dx, "particles": sim.n, "steps": steps, "wall_s": wall,
            "particle_steps_per_s": rate, "ns_per_particle_step": 1e9 / rate,
            "ms_per_step": {k: 1e3 * v / steps for k, v in sim.timings.items()}}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", type=Path, default=ROOT / "configs" / "dam_break.yaml")
    ap.add_argument("--dx", type=float, nargs="+", default=[2e-3, 1.41e-3, 1e-3, 7.1e-4, 5.3e-4])
    ap.add_argument("--seconds", type=float, default=8.0, help="wall time per resolution")
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    rows = []
    for dx in args.dx:
        res = measure(args.config, dx, args.seconds, args.threads)
        rows.append(res)
        if not args.json:
            stages = ", ".join(f"{k} {v:.2f}" for k, v in res["ms_per_step"].items())
            print(f"dx {dx:g}: {res['particles']:,} particles, {res['steps']} steps in "
                  f"{res['wall_s']:.1f} s: {res['particle_steps_per_s'] / 1e6:.3f} M "
                  f"particle-steps/s = {res['ns_per_particle_step']:.0f} ns each; ms/step: "
                  f"{stages}", flush=True)
    cost = [r["ns_per_particle_step"] for r in rows]
    summary = {"config": str(args.config), "machine": platform.platform(), "rows": rows,
               "spread": max(cost) / min(cost)}
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"cost per particle-step: {min(cost):.0f}-{max(cost):.0f} ns, largest / smallest "
              f"= {summary['spread']:.2f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
