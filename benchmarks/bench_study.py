#!/usr/bin/env python3
"""How well a study fills the machine: N equal variants on W workers against one run alone.

    python benchmarks/bench_study.py                      # 4 variants, 2 workers, rings
    python benchmarks/bench_study.py --variants 6 --workers 2 --set time.t_end=4e-3

Runs one variant alone (`hydrosph run`, one numba thread), then `hydrosph study` of N copies of
it that differ only in their title (so the physics and the cost are the same), and prints the
ratio  study wall time / (ceil(N / W) x the single run's wall time);  issue 12's target is at
most 1.15. Both are whole commands, started from the shell: the study's time includes starting
the Dask cluster and combining the results. Run it on an otherwise idle machine.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ["dx=0.0015", "time.dt=2e-7", "time.t_end=2e-3", "output.every=1e-4"]


def timed(cmd: list[str]) -> float:
    env = dict(os.environ, NUMBA_NUM_THREADS="1")
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, cwd=ROOT, env=env, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default=str(ROOT / "configs" / "rubber_rings.yaml"))
    ap.add_argument("--set", action="append", default=None, help="overrides of the variant")
    ap.add_argument("--variants", type=int, default=4)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    sets = args.set or DEFAULT
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        sets_args = [a for s in sets for a in ("--set", s)]
        hydrosph = [sys.executable, "-m", "hydrosph"]
        timed([*hydrosph, "run", args.config, *sets_args, "-q", "-o", str(tmp / "warm.nc")])
        single = timed([*hydrosph, "run", args.config, *sets_args, "-q",
                        "-o", str(tmp / "single.nc")])
        spec = tmp / "study.yaml"
        spec.write_text(json.dumps({
            "base": str(Path(args.config).resolve()), "set": sets,
            "variants": {f"copy{k}": {"title": f"copy {k}"} for k in range(args.variants)}}))
        study = timed([*hydrosph, "study", str(spec), "-o", str(tmp / "out"), "-q",
                       "--workers", str(args.workers)])
    rounds = math.ceil(args.variants / args.workers)
    ratio = study / (rounds * single)
    print(json.dumps({"single_run_s": round(single, 2), "study_s": round(study, 2),
                      "variants": args.variants, "workers": args.workers, "rounds": rounds,
                      "ratio": round(ratio, 3), "target": 1.15, "met": ratio <= 1.15}))


if __name__ == "__main__":
    main()
