#!/usr/bin/env python3
"""How a run shares the machine: its throughput alone, next to one busy single-threaded process,
and next to a second run like it, for each threading set-up.

    python benchmarks/bench_sharing.py                         # the gate's quick preset, 2 threads
    python benchmarks/bench_sharing.py --setups omp,workqueue --steps 300 --repeats 5

Each measurement is `benchmarks/bench_rings.py --json` in its own process (compiled passes from
the cache, timed steps only). "busy" is a pure-Python loop on one core (like a post-processing
script); "pair" starts two runs at once and reports each. Prints one table and, with --json, one
JSON line. Issue 13's targets: busy >= 45 % and pair >= 40 % of alone, per run.

Set-ups (`--setups`, comma separated):
  omp            numba's OpenMP layer, libgomp's default waiting (spins before sleeping);
                 hydrosph leaves a layer the user chose as it is
  omp-passive    the same with OMP_WAIT_POLICY=PASSIVE (idle threads sleep at once)
  omp-spin10k    OpenMP spinning 10,000 times before sleeping (GOMP_SPINCOUNT)
  workqueue      numba's built-in work queue
  tbb            Intel TBB (a dependency of hydrosph on x86-64 Linux and Windows)
  hydrosph       nothing set: what hydrosph chooses (TBB where installed, else passive OpenMP)
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

SETUPS = {
    "omp": {"NUMBA_THREADING_LAYER": "omp", "OMP_WAIT_POLICY": None},
    "omp-passive": {"NUMBA_THREADING_LAYER": "omp", "OMP_WAIT_POLICY": "PASSIVE"},
    "omp-spin10k": {"NUMBA_THREADING_LAYER": "omp", "OMP_WAIT_POLICY": None,
                    "GOMP_SPINCOUNT": "10000"},
    "workqueue": {"NUMBA_THREADING_LAYER": "workqueue", "OMP_WAIT_POLICY": None},
    "tbb": {"NUMBA_THREADING_LAYER": "tbb", "OMP_WAIT_POLICY": None},
    "hydrosph": {"NUMBA_THREADING_LAYER": None, "OMP_WAIT_POLICY": None},
}
KEYS = ("NUMBA_THREADING_LAYER", "OMP_WAIT_POLICY", "GOMP_SPINCOUNT")


def environment(setup: str) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in KEYS}
    env.update({k: v for k, v in SETUPS[setup].items() if v is not None})
    return env


def bench_cmd(args) -> list[str]:
    return [sys.executable, str(HERE / "bench_rings.py"), "--config", str(args.config),
            "--dx", str(args.dx), "--steps", str(args.steps), "--repeats", str(args.repeats),
            "--threads", str(args.threads), "--json"]


def rate(proc: subprocess.Popen) -> dict:
    out, err = proc.communicate()
    if proc.returncode:
        raise SystemExit(f"benchmark failed ({proc.returncode}):\n{err}")
    return json.loads(out.strip().splitlines()[-1])


def measure(setup: str, args) -> dict:
    env = environment(setup)
    start = lambda: subprocess.Popen(bench_cmd(args), cwd=ROOT, env=env, text=True,  # noqa: E731
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    rate(start())                                   # warm the cache for this layer
    alone = rate(start())
    busy = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        time.sleep(0.5)
        with_busy = rate(start())
    finally:
        busy.kill()
        busy.wait()
    a, b = start(), start()
    pair = [rate(a), rate(b)]
    solo = alone["particle_steps_per_s"]
    return {"setup": setup, "layer": alone.get("threading_layer"), "alone": solo,
            "busy": with_busy["particle_steps_per_s"] / solo,
            "pair": [p["particle_steps_per_s"] / solo for p in pair]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", type=Path, default=ROOT / "configs" / "elastic_gate.yaml")
    ap.add_argument("--dx", type=float, default=0.0025, help="particle spacing [m]")
    ap.add_argument("--steps", type=int, default=400, help="steps per timed repeat")
    ap.add_argument("--repeats", type=int, default=3, help="timed repeats per process (median)")
    ap.add_argument("--threads", type=int, default=2, help="numba threads per run")
    ap.add_argument("--setups", default="omp,omp-passive,workqueue,hydrosph")
    ap.add_argument("--rounds", type=int, default=1, help="repeat the whole table (medians)")
    ap.add_argument("--json", action="store_true", help="also print one JSON line")
    args = ap.parse_args(argv)
    names = [s.strip() for s in args.setups.split(",") if s.strip()]
    bad = [s for s in names if s not in SETUPS]
    if bad:
        ap.error(f"--setups: unknown {bad}; choose from {sorted(SETUPS)}")
    rows = {s: [] for s in names}
    for _ in range(args.rounds):      # the set-ups alternate, so drifts of the machine spread
        for s in names:
            rows[s].append(measure(s, args))
    table = []
    for s, ms in rows.items():
        table.append({"setup": s, "layer": ms[0]["layer"],
                      "alone": statistics.median(m["alone"] for m in ms),
                      "busy": statistics.median(m["busy"] for m in ms),
                      "pair": statistics.median(min(m["pair"]) for m in ms),
                      "pair_max": statistics.median(max(m["pair"]) for m in ms)})
    print(f"{'set-up':12} {'layer':10} {'alone [particle-steps/s]':>25} "
          f"{'next to busy':>13} {'pair (slower, faster)':>22}")
    for r in table:
        print(f"{r['setup']:12} {str(r['layer']):10} {r['alone']:25.3e} {r['busy']:12.0%} "
              f"{r['pair']:10.0%}, {r['pair_max']:.0%}")
    if args.json:
        print(json.dumps({"rows": table, "steps": args.steps, "repeats": args.repeats,
                          "threads": args.threads, "dx": args.dx, "config": str(args.config)}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
