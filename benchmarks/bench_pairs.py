#!/usr/bin/env python3
"""What the half-pair engine buys: a config stepped with ``neighbours.pairs: gather`` (each
particle's row from its own neighbours: every pair twice) and ``half`` (each pair once, added
to both particles), alternating rounds in one invocation (no output).

    python benchmarks/bench_pairs.py                                     # rings, gate, dam break
    python benchmarks/bench_pairs.py --config configs/elastic_gate.yaml --steps 300 --rounds 5
    python benchmarks/bench_pairs.py --threads 1 --json

Both simulations are built (and compiled) first, sorted by cell as a run is after its first
neighbour rebuild, then step the same trajectory round after round: round r of each covers the
same simulated time. Prints per round and variant the ms per step and per pair pass, then the
medians and their ratio (gather / half, > 1 = the half-pair engine is faster), and the
particle-steps per second.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import sys
from pathlib import Path

from _timing import timed_steps

ROOT = Path(__file__).resolve().parent.parent
CONFIGS = ("rubber_rings.yaml", "elastic_gate.yaml", "dam_break.yaml")
MODES = ("gather", "half")


def build(config: Path, mode: str, threads: int | None, extra: list[str]):
    import hydrosph
    from hydrosph.simulation import Simulation

    over = [f"neighbours.pairs={mode}", *extra] + ([f"threads={threads}"] if threads else [])
    cfg = hydrosph.load_config(config, overrides=over)
    sim = Simulation(cfg)
    x = sim.store.arrays["x"]
    sim.store.reorder(sim.nl.sort_permutation(x))  # as after a run's first rebuild
    sim.refresh_rows()
    sim.nl.build(sim.store.arrays["x"])
    sim.evaluate()
    return sim, cfg.step_dt()


def round_of(sim, dt: float, steps: int) -> dict:
    wall = timed_steps(sim, dt, steps)
    return {"ms_per_step": 1e3 * wall / steps, "particle_steps_per_s": sim.n * steps / wall,
            "stages": {k: 1e3 * v / steps for k, v in sim.timings.items()
                       if k.startswith("pass:") or k == "solid substeps"}}


def bench(config: Path, steps: int, rounds: int, threads: int | None, extra: list[str],
          quiet: bool) -> dict:
    sims = {m: build(config, m, threads, extra) for m in MODES}
    runs = {m: [] for m in MODES}
    for r in range(rounds):
        for m in MODES:
            res = round_of(*sims[m], steps)
            runs[m].append(res)
            if not quiet:
                st = ", ".join(f"{k.removeprefix('pass:')} {v:.2f}" for k, v in res["stages"].items())
                print(f"  round {r + 1} {m:6s}: {res['ms_per_step']:.2f} ms/step "
                      f"({res['particle_steps_per_s'] / 1e6:.3f} M particle-steps/s); {st}",
                      flush=True)
    med = {m: statistics.median(x["ms_per_step"] for x in runs[m]) for m in MODES}
    stages = {m: {k: statistics.median(x["stages"][k] for x in runs[m]) for k in runs[m][0]["stages"]}
              for m in MODES}
    n = sims["half"][0].n
    return {"config": config.name, "particles": n, "steps_per_round": steps,
            "median_ms_per_step": med, "ratio": med["gather"] / med["half"],
            "median_stage_ms": stages,
            "median_particle_steps_per_s": {m: n / (1e-3 * med[m]) for m in MODES},
            "neighbours_per_particle": sims["half"][0].nl.mean_neighbours, "runs": runs}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", type=Path, action="append",
                    help="config (repeatable; default: the rings, the gate, the dam break)")
    ap.add_argument("--steps", type=int, default=200, help="steps per round (default 200)")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--threads", type=int, default=None, help="numba threads (default: all)")
    ap.add_argument("--set", dest="extra", action="append", default=[], metavar="KEY=VALUE",
                    help="config override for both variants (repeatable)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    configs = args.config or [ROOT / "configs" / c for c in CONFIGS]
    out = {"machine": platform.platform(), "threads": args.threads, "cases": []}
    for config in configs:
        if not args.json:
            print(f"{config.name}:", flush=True)
        res = bench(config, args.steps, args.rounds, args.threads, args.extra, args.json)
        out["cases"].append(res)
        if not args.json:
            g, h = res["median_stage_ms"]["gather"], res["median_stage_ms"]["half"]
            st = ", ".join(f"{k.removeprefix('pass:')} {g[k]:.2f} -> {h[k]:.2f}" for k in g
                           if k.startswith("pass:") and g[k] > 0.05)
            ps = res["median_particle_steps_per_s"]
            print(f"  {res['particles']} particles: gather {res['median_ms_per_step']['gather']:.2f}"
                  f" ms/step, half {res['median_ms_per_step']['half']:.2f} ms/step: "
                  f"{res['ratio']:.2f}x ({ps['gather'] / 1e6:.3f} -> {ps['half'] / 1e6:.3f} M "
                  f"particle-steps/s); ms per pass: {st}", flush=True)
    if args.json:
        print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
