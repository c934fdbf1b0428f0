#!/usr/bin/env python3
"""Throughput of a case: the rubber rings at paper resolution (dx = 0.5 mm, 17,584 particles) by
default, any config with ``--config`` (e.g. configs/elastic_gate.yaml: 16,800 particles).

Runs the case for a fixed number of steps (no output) and
prints particle-steps per second, the time per stage of a step, the neighbour-list rebuilds and
the peak memory. Compile time (or the cache load) is excluded and reported on its own.

    python benchmarks/bench_rings.py                    # 2000 steps, all threads
    python benchmarks/bench_rings.py --handfused        # + composed vs hand-fused interaction pass
    python benchmarks/bench_rings.py --compare-pysph    # + PySPH 1.0b2 rings, same machine
    python benchmarks/bench_rings.py --json             # one JSON line
    python benchmarks/bench_rings.py --config configs/elastic_gate.yaml --steps 500

``--compare-pysph`` runs benchmarks/pysph_rings.py (which creates its own virtual environment
with PySPH the first time: a few minutes) right after the hydrosph measurement and prints the
ratio of the two throughputs.
"""

from __future__ import annotations

import argparse
import json
import platform
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent


def measure(steps: int, dx: float | None, threads: int | None, repeats: int,
            config: Path = ROOT / "configs" / "rubber_rings.yaml", extra=()) -> dict:
    import numba

    import hydrosph
    from hydrosph.simulation import Simulation

    over = ([f"dx={dx}"] if dx else []) + ([f"threads={threads}"] if threads else []) + list(extra)
    cfg = hydrosph.load_config(config, overrides=over)
    t0 = time.perf_counter()
    sim = Simulation(cfg)
    sim.evaluate()
    setup = time.perf_counter() - t0
    dt = cfg.step_dt() or sim.stable_dt()
    rates = []
    for _ in range(repeats):
        for k in sim.timings:
            sim.timings[k] = 0.0
        builds0 = sim.nl.builds
        t0 = time.perf_counter()
        for _ in range(steps):
            sim.step(dt)
        wall = time.perf_counter() - t0
        rates.append(sim.n * steps / wall)
    stage = {k: v / steps * 1e3 for k, v in sim.timings.items() if k != "integrate"}
    stage["integrator+python"] = (sim.timings["integrate"] - sum(
        v for k, v in sim.timings.items() if k.startswith("pass:"))) / steps * 1e3
    return {
        "particles": sim.n, "steps": steps, "repeats": repeats,
        "particle_steps_per_s": statistics.median(rates), "all_runs": rates,
        "ms_per_step_by_stage": stage, "neighbour_builds": sim.nl.builds - builds0,
        "mean_neighbours": sim.nl.mean_neighbours, "threads": numba.get_num_threads(),
        "threading_layer": _layer(),
        "setup_and_first_eval_s": setup,
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        "sim": sim,
    }


def _layer() -> str | None:
    """The numba threading layer in use (None before a parallel region ran)."""
    import numba

    try:
        return numba.threading_layer()
    except ValueError:
        return None


def handfused(sim, reps: int = 50) -> dict:
    sys.path.insert(0, str(HERE))
    import handfused as hf

    compiled = next(p for p in sim.passes if p.stage == "interaction")
    f = sim.store.f
    A = sim.store.arrays
    sim.evaluate()

    def generated():
        A["a"].fill(0.0), A["drho"].fill(0.0)
        compiled(f, sim.nl, sim.h, sim.r2max)

    def fused():
        A["a"].fill(0.0), A["drho"].fill(0.0)
        hf.run_interaction(sim)

    generated()
    ref = (A["a"].copy(), A["drho"].copy(), A["grad_v"].copy())
    fused()
    diff = max(float(np.abs(x - y).max() / max(np.abs(x).max(), 1e-300))
               for x, y in zip(ref, (A["a"], A["drho"], A["grad_v"])))
    times = {"generated": [], "hand_fused": []}
    for _ in range(reps):
        for name, fn in (("generated", generated), ("hand_fused", fused)):
            t0 = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - t0)
    g = statistics.median(times["generated"])
    h = statistics.median(times["hand_fused"])
    return {"generated_ms": g * 1e3, "hand_fused_ms": h * 1e3, "ratio": g / h,
            "max_relative_difference": diff}


def pysph(steps: int, threads: int) -> dict:
    cmd = [sys.executable, str(HERE / "pysph_rings.py"), "--json", "--threads", str(threads),
           "--steps", str(steps), "--repeats", "3"]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        raise SystemExit(f"PySPH baseline failed:\n{res.stderr[-2000:]}")
    line = [l for l in res.stdout.splitlines() if l.strip().startswith("{")][-1]
    out = json.loads(line)
    first = out["results"][0]
    return {"pysph_version": out.get("pysph_version"), "integrator": out.get("integrator"),
            "evaluations_per_step": out.get("evaluations_per_step"), **first}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=2000, help="steps per timed repeat")
    ap.add_argument("--repeats", type=int, default=3, help="timed repeats (median reported)")
    ap.add_argument("--config", type=Path, default=ROOT / "configs" / "rubber_rings.yaml",
                    help="case config (default: the rubber rings)")
    ap.add_argument("--dx", type=float, default=None, help="particle spacing [m] (default: the config's)")
    ap.add_argument("--threads", type=int, default=None, help="numba threads (default all)")
    ap.add_argument("--handfused", action="store_true", help="compare with a hand-fused loop")
    ap.add_argument("--compare-pysph", action="store_true", help="also run PySPH's rings example")
    ap.add_argument("--pysph-steps", type=int, default=1500, help="steps of the PySPH run")
    ap.add_argument("--set", dest="extra", action="append", default=[], metavar="KEY=VALUE",
                    help="config override (repeatable), e.g. --set neighbours.pairs=gather")
    ap.add_argument("--json", action="store_true", help="print one JSON line")
    args = ap.parse_args(argv)

    r = measure(args.steps, args.dx, args.threads, args.repeats, args.config, args.extra)
    r["config"] = str(args.config)
    sim = r.pop("sim")
    if args.handfused:
        r["handfused"] = handfused(sim)
    if args.compare_pysph:
        base = pysph(args.pysph_steps, r["threads"])
        r["pysph"] = base
        r["ratio_vs_pysph"] = r["particle_steps_per_s"] / base["particle_steps_per_s"]
    r["machine"] = f"{platform.node()} {platform.machine()} {platform.processor() or ''}".strip()
    r["date"] = time.strftime("%Y-%m-%d")
    if args.json:
        print(json.dumps(r))
        return 0
    print(f"hydrosph {Path(r['config']).stem}: {r['particles']} particles, {r['steps']} steps x {r['repeats']}, "
          f"{r['threads']} threads, {r['mean_neighbours']:.1f} neighbours/particle in the list")
    print(f"  particle-steps/s (median): {r['particle_steps_per_s'] / 1e6:.3f} M   "
          f"(runs: {', '.join(f'{x / 1e6:.3f}' for x in r['all_runs'])})")
    print("  ms per step by stage: " + ", ".join(f"{k} {v:.3f}" for k, v in
                                                   r["ms_per_step_by_stage"].items()))
    print(f"  neighbour rebuilds in the last repeat: {r['neighbour_builds']}; set-up + first "
          f"evaluation {r['setup_and_first_eval_s']:.2f} s; peak RSS {r['peak_rss_mb']:.0f} MB")
    if "handfused" in r:
        h = r["handfused"]
        print(f"  interaction pass: generated {h['generated_ms']:.3f} ms vs hand-fused "
              f"{h['hand_fused_ms']:.3f} ms -> {h['ratio']:.2f}x (max rel. diff "
              f"{h['max_relative_difference']:.1e})")
    if "pysph" in r:
        b = r["pysph"]
        print(f"  PySPH {b.get('pysph_version', '?')} rings: "
              f"{b['particle_steps_per_s'] / 1e6:.3f} M particle-steps/s -> ratio "
              f"{r['ratio_vs_pysph']:.1f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
