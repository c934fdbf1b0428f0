"""Ablation of the paper's two corrections, KGC (Eq 15-16) and CD-FSIT (Eq 27-31), in the gate
and plate cases: run each variant of a config and tabulate what changes.

    python docs/validation/ablation.py --case gate --t-end 0.2 --out runs/ablation --jobs 2
    python docs/validation/ablation.py --case plate --t-end 0.3 --out runs/ablation --jobs 2
    python docs/validation/ablation.py --case gate --out runs/ablation --table-only

Variants (each one `hydrosph run CONFIG --set ...`; the overrides are printed with the table):

* ``base``           - the config as shipped (KGC and CD-FSIT on);
* ``no_kgc``         - ``terms.kgc.enabled=false``: every term on the plain kernel gradient;
* ``eq11``           - ``terms.continuity.interface_correction=false``: Eq 11 instead of the
  interface density rate of Eq 31 across materials;
* ``no_fs_repulsion`` - the soft repulsion of Eq 27-30 only at walls, not between fluid and solid;
* ``no_fsit``        - both of the last two: the fluid sees the solid through Eq 11-12 alone.

A variant whose output already exists is not run again (delete the file to rerun it); a run
that fails (exit 1: a particle faster than c0) keeps its output with status ``failed`` and is
tabulated up to where it got. With ``--jobs 2`` on a 2-core machine each run gets one thread.
Cases: ``gate`` uses configs/elastic_gate.yaml (the paper's solid), ``plate``
configs/elastic_plate_impact_tl.yaml (the verified solid; the paper's tears, docs/validation.md).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CONFIGS = {"gate": ROOT / "configs" / "elastic_gate.yaml",
           "plate": ROOT / "configs" / "elastic_plate_impact_tl.yaml"}
EQ11 = ["terms.continuity.interface_correction=false"]
WALLS_ONLY = ["terms.repulsion.between=[[fluid, wall], [solid, wall]]"]
VARIANTS = {
    "base": [],
    "no_kgc": ["terms.kgc.enabled=false"],
    "eq11": EQ11,
    "no_fs_repulsion": WALLS_ONLY,
    "no_fsit": EQ11 + WALLS_ONLY,
}


def command(case: str, variant: str, out: Path, t_end: float | None, threads: int | None,
            extra: list[str]) -> list[str]:
    cmd = [sys.executable, "-m", "hydrosph", "run", str(CONFIGS[case]), "-o", str(out)]
    if threads is not None:
        cmd += ["--set", f"threads={threads}"]
    if t_end is not None:
        cmd += ["--set", f"time.t_end={t_end}"]
    for s in VARIANTS[variant] + extra:
        cmd += ["--set", s]
    return cmd


def run_all(case: str, variants: list[str], outdir: Path, t_end, jobs: int, extra) -> None:
    threads = 1 if jobs > 1 else None  # two jobs with 2 OpenMP threads each stall each other
    todo = [v for v in variants if not (outdir / f"{case}_{v}.nc").exists()]
    running = []  # (variant, process, its log file, start time)
    while todo or running:
        while todo and len(running) < jobs:
            v = todo.pop(0)
            cmd = command(case, v, outdir / f"{case}_{v}.nc", t_end, threads, extra)
            log = open(outdir / f"{case}_{v}.log", "w")
            print(f"start {v}: {' '.join(cmd[2:])}", flush=True)
            proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)
            running.append((v, proc, log, time.time()))
        time.sleep(5)
        for item in list(running):
            v, proc, log, t0 = item
            if proc.poll() is not None:
                log.close()
                print(f"done {v}: exit {proc.returncode} after {(time.time() - t0) / 60:.1f} min",
                      flush=True)
                running.remove(item)


def table(case: str, variants: list[str], outdir: Path, ref_dir=None) -> str:
    import xarray as xr

    from hydrosph.errors import InputError
    from hydrosph.validation import compare, interface

    head = ("| variant | status, t reached [s] | peak dx [mm] (error) | t peak [s] | peak dy [mm] | "
            "RMS dx [mm] | min fluid-solid gap [dx] | fluid within 0.5 dx | interface fluid "
            "ρ/ρ0 - 1 | pressure noise [Pa]: interface (all fluid) | largest solid pair strain | "
            "wall [min] |")
    ncol = head.count("|") - 1
    lines = [head, "|" + "---|" * ncol]
    for v in variants:
        path = outdir / f"{case}_{v}.nc"
        if not path.exists():
            path = path.with_suffix(".nc.partial")
        if not path.exists():
            lines.append(f"| {v} | not run |" + " |" * (ncol - 2))
            continue
        with xr.open_dataset(path) as ds:
            try:
                _, rows = compare(ds, ref_dir)
            except InputError as exc:  # a run that has just started
                lines.append(f"| {v} | {exc} |" + " |" * (ncol - 2))
                continue
            first = {}  # per component, the first reference curve the targets apply to
            for r in rows:
                if r["target"]:
                    first.setdefault(r["component"], r)
            m = interface(ds)
            dx = first["dx"]
            dy = f"{1e3 * first['dy']['peak']:.1f}" if "dy" in first else "-"
            lines.append(
                f"| {v} | {ds.attrs.get('status', 'running')}, {float(ds.probe_time.values[-1]):.3f} | "
                f"{1e3 * dx['peak']:.1f} ({100 * dx['peak_error']:+.1f} %) | {dx['t_peak']:.3f} | {dy} | "
                f"{1e3 * dx['rms']:.2f} | {m['min_gap']:.2f} | {m['inside']:.0f} | "
                f"{1e3 * m['rho_interface']:+.2f} ‰ | {m['p_noise_interface']:.0f} "
                f"({m['p_noise_fluid']:.0f}) | {m['pair_strain']:.2f} | "
                f"{float(ds.attrs.get('wall_time_s', 0)) / 60:.0f} |")
    refs = "the experiment, digitisation A" if case == "gate" else "PFEM (Idelsohn 2008)"
    notes = [f"Errors and RMS against {refs}, over the run's time span.", "", "Overrides:"]
    notes += [f"* `{v}`: " + (" ".join(f"`--set {s}`" for s in VARIANTS[v]) or "none")
              for v in variants]
    return "\n".join(lines + [""] + notes)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--case", choices=sorted(CONFIGS), required=True)
    p.add_argument("--variants", nargs="+", choices=list(VARIANTS), default=list(VARIANTS))
    p.add_argument("--out", type=Path, required=True, help="folder for the runs and logs")
    p.add_argument("--t-end", type=float, help="simulated time [s] (default: the config's)")
    p.add_argument("--jobs", type=int, default=1, help="runs at once (each on 1 thread if > 1)")
    p.add_argument("--set", action="append", default=[], dest="extra",
                   help="an override for every variant, e.g. --set dx=0.002")
    p.add_argument("--table-only", action="store_true", help="tabulate the existing runs")
    p.add_argument("--reference", help="folder of the reference CSVs")
    args = p.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    if not args.table_only:
        run_all(args.case, args.variants, args.out, args.t_end, max(1, args.jobs), args.extra)
    print(table(args.case, args.variants, args.out, args.reference))
    return 0


if __name__ == "__main__":
    sys.exit(main())
