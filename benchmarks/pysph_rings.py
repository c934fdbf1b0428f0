#!/usr/bin/env python3
"""Baseline throughput of PySPH's own rubber-rings example (stdlib only).

What it measures
----------------
PySPH ships ``pysph.examples.solid_mech.rings``: two elastic rings (inner
radius 3 cm, outer 4 cm, dx = 0.5 mm, h = 1.5 dx) flying into each other,
17,592 particles in 2D, solved with ``ElasticSolidsScheme`` (cubic-spline
kernel, linked-list NNPS, ``EPECIntegrator`` = predict-evaluate-correct, i.e.
2 acceleration evaluations per time step, fixed dt = 1e-8 s).

This script runs that example unmodified, on the Cython backend with OpenMP
(``--openmp`` and ``OMP_NUM_THREADS=N``), for a fixed number of time steps
(``--max-steps``, output disabled), and reports

    particle-steps per second = particles x steps / stepping wall time.

The stepping wall time is PySPH's own "Run took" number, i.e. ``cpu_time`` in
the ``rings.info`` file it writes into its output directory (despite the name
it is ``time.time()`` wall time around ``solver.solve()``). It excludes the
setup phase, in which PySPH generates and compiles (Cython + g++) the
equation kernels; a short warm-up run is done first anyway so the compiled
module is cached in ``~/.pysph`` and every timed run has the same setup.
The step count is read back from PySPH's ``profile_info.csv``
(``Integrator.stage1`` calls) and checked against ``--max-steps``.

Contention
----------
OpenMP with 2 threads on a 2-core machine degrades badly (up to ~5x) when
any other process wants CPU, so each run records how many cores' worth of
CPU *other* processes used meanwhile (from /proc/stat minus this run's own
rusage). Before each run the script waits (``--wait-idle``) for the machine
to go quiet, and a run during which others used more than ``--idle-load``
cores is discarded and redone (``--retries``). The table shows that load
per run; numbers with a non-zero load are not a valid baseline.

Why
---
It is the baseline the hydrosph rings benchmark is compared against, on the
same machine and the same number of threads: hydrosph's target is >= 3x this
particle-steps/s figure.

Installation
------------
PySPH is installed into a separate virtual environment (default
``~/.cache/hydrosph/pysph-venv``, ``--venv PATH`` to change) that is created
if missing. Versions are pinned (see ``PINS``) because newer ones break:
NumPy >= 2.4 turns ``"%g" % one_element_array`` into a TypeError, which the
rings example does in ``create_particles``. PySPH is built from its sdist with
``--no-build-isolation`` so its extensions are compiled against the pinned
NumPy/Cython of the venv. Building takes ~2-3 minutes on 2 cores; the first
run of the example compiles its kernels (~15 s).

Examples
--------
    python3 benchmarks/pysph_rings.py                  # 2 threads, 3 runs
    python3 benchmarks/pysph_rings.py --threads 1,2    # compare 1 vs 2 threads
    python3 benchmarks/pysph_rings.py --json --repeats 1 --steps 300
"""

import argparse
import csv
import json
import os
import platform
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

DEFAULT_VENV = os.path.join("~", ".cache", "hydrosph", "pysph-venv")
PYSPH_VERSION = "1.0b2"
EXAMPLE = "pysph.examples.solid_mech.rings"

# Build/runtime dependencies, pinned to a set known to build and run
# pysph==1.0b2 on CPython 3.11 (x86_64, gcc).
PINS = [
    "numpy==2.3.5",      # 2.4 breaks rings.py ("%g" % 1-element array)
    "cython==3.3.2",
    "mako==1.4.3",
    "compyle==0.9.1",
    "cyarray==1.2",
    "beaker==1.14.1",
    "pytools==2026.1.1",
]
REPORTED_PACKAGES = ["pysph", "numpy", "cython", "compyle", "cyarray",
                     "mako", "beaker", "pytools", "setuptools"]


def log(msg):
    print("[pysph_rings] " + msg, file=sys.stderr, flush=True)


def venv_python(venv):
    return os.path.join(venv, "bin", "python")


def run_checked(cmd, **kw):
    log("$ " + " ".join(cmd))
    subprocess.run(cmd, check=True, **kw)


def installed_version(py, module):
    """Version string of `module` importable by interpreter `py`, or None."""
    if not os.path.exists(py):
        return None
    r = subprocess.run(
        [py, "-c", "import %s as m; print(m.__version__)" % module],
        capture_output=True, text=True)
    return r.stdout.strip() if r.returncode == 0 else None


def ensure_pysph(venv, base_python, version, allow_install, build_log):
    """Create the venv and install PySPH into it unless already there."""
    py = venv_python(venv)
    have = installed_version(py, "pysph")
    if have == version:
        return py
    if not allow_install:
        sys.exit("pysph %s not found in %s (have: %s); rerun without "
                 "--no-install" % (version, venv, have))
    if not os.path.exists(py):
        os.makedirs(os.path.dirname(os.path.abspath(venv)), exist_ok=True)
        run_checked([base_python, "-m", "venv", venv])
    pip = [py, "-m", "pip", "install", "--disable-pip-version-check"]
    run_checked(pip + ["-U", "pip", "setuptools", "wheel"])
    run_checked(pip + PINS)
    log("building pysph==%s from source (a few minutes); log: %s"
        % (version, build_log))
    t0 = time.time()
    with open(build_log, "w") as fh:
        r = subprocess.run(pip + ["--no-build-isolation", "-v",
                                  "pysph==%s" % version],
                           stdout=fh, stderr=subprocess.STDOUT)
    if r.returncode != 0:
        sys.exit("pysph build failed (rc=%d), see %s" % (r.returncode,
                                                          build_log))
    log("pysph built in %.0f s" % (time.time() - t0))
    have = installed_version(py, "pysph")
    if have != version:
        sys.exit("pysph import failed after install (got %r)" % have)
    return py


def package_versions(py):
    code = ("import json, importlib.metadata as md\n"
            "out = {}\n"
            "for n in %r:\n"
            "    try: out[n] = md.version(n)\n"
            "    except Exception: out[n] = None\n"
            "print(json.dumps(out))\n" % (REPORTED_PACKAGES,))
    r = subprocess.run([py, "-c", code], capture_output=True, text=True,
                       check=True)
    vers = json.loads(r.stdout)
    vers["python"] = subprocess.run(
        [py, "-c", "import platform; print(platform.python_version())"],
        capture_output=True, text=True).stdout.strip()
    try:
        vers["gcc"] = subprocess.run(["gcc", "-dumpfullversion"],
                                     capture_output=True,
                                     text=True).stdout.strip() or None
    except OSError:
        vers["gcc"] = None
    return vers


def _cpu_stat():
    """(busy, steal) CPU seconds of the whole machine from /proc/stat."""
    try:
        with open("/proc/stat") as fh:
            f = [int(v) for v in fh.readline().split()[1:]]
    except (OSError, ValueError):
        return None
    tck = os.sysconf("SC_CLK_TCK")
    f += [0] * (8 - len(f))
    busy = f[0] + f[1] + f[2] + f[5] + f[6]   # user nice system irq softirq
    return busy / tck, f[7] / tck


def _children_cpu():
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def wait_for_idle(max_wait, max_load, interval=2.0, quiet_samples=3):
    """Wait (at most max_wait s) until other processes use < max_load cores
    for `quiet_samples` consecutive intervals. Returns seconds waited."""
    t0 = time.time()
    quiet = 0
    prev = _cpu_stat()
    if prev is None or max_wait <= 0:
        return 0.0
    warned = False
    while time.time() - t0 < max_wait:
        time.sleep(interval)
        cur = _cpu_stat()
        load = (cur[0] - prev[0]) / interval
        prev = cur
        quiet = quiet + 1 if load < max_load else 0
        if quiet >= quiet_samples:
            break
        if not warned and load >= max_load:
            log("machine busy (%.2f cores used by others); waiting up to "
                "%.0f s for it to go idle" % (load, max_wait))
            warned = True
    else:
        log("machine still busy after %.0f s; measuring anyway" % max_wait)
    return time.time() - t0


def _log_block(text, header):
    """Text of the dashed block following `header` in PySPH's log."""
    m = re.search(re.escape(header) + r"\s*\n-+\n(.*?)\n-+", text, re.S)
    return m.group(1).strip() if m else None


def run_once(py, threads, steps, extra_args, keep_dir=None):
    """Run the example once; return a dict with the measured numbers."""
    outdir = keep_dir or tempfile.mkdtemp(prefix="pysph_rings_")
    env = dict(os.environ, OMP_NUM_THREADS=str(threads))
    cmd = [py, "-m", EXAMPLE, "--openmp", "--max-steps", str(steps),
           "--disable-output", "-q", "-d", outdir] + list(extra_args)
    st0, ch0, t0 = _cpu_stat(), _children_cpu(), time.time()
    r = subprocess.run(cmd, env=env, capture_output=True, text=True)
    total = time.time() - t0
    st1, ch1 = _cpu_stat(), _children_cpu()
    own = ch1 - ch0
    # cores' worth of CPU used by *other* processes while this run ran:
    # the benchmark is only meaningful when this is ~0
    foreign = (max(0.0, (st1[0] - st0[0]) - own) / total
               if st0 and st1 else None)
    steal = (st1[1] - st0[1]) / total if st0 and st1 else None
    try:
        if r.returncode != 0:
            sys.stderr.write(r.stdout + r.stderr)
            sys.exit("PySPH run failed (rc=%d): %s" % (r.returncode,
                                                       " ".join(cmd)))
        with open(os.path.join(outdir, "rings.info")) as fh:
            info = json.load(fh)
        if not info.get("completed"):
            sys.exit("PySPH did not report completion: %r" % info)
        done = None
        prof = os.path.join(outdir, "profile_info.csv")
        if os.path.exists(prof):
            with open(prof) as fh:
                for row in csv.DictReader(fh):
                    if row.get("function") == "Integrator.stage1":
                        done = int(row["calls"])
        with open(os.path.join(outdir, "rings.log")) as fh:
            logtext = fh.read()
        m = re.search(r"No of particles:\s*\n(.*?)\n-+", logtext, re.S)
        nparts = sum(int(v) for v in re.findall(r":\s*(\d+)",
                                                m.group(1))) if m else None
        setup = re.search(r"Setup took: ([0-9.]+) secs", logtext)
        return {
            "threads": threads,
            "particles": nparts,
            "steps": done if done is not None else steps,
            "steps_verified": done is not None,
            "seconds": float(info["cpu_time"]),
            "setup_seconds": float(setup.group(1)) if setup else None,
            "process_seconds": total,
            "cores_used": own / total,
            "foreign_load_cores": foreign,
            "steal_cores": steal,
            "integrator": _log_block(logtext, "Using integrator:"),
            "kernel": _log_block(logtext, "Using kernel:"),
            "nnps": _log_block(logtext, "Using nnps:"),
        }
    finally:
        if keep_dir is None:
            shutil.rmtree(outdir, ignore_errors=True)


def main(argv=None):
    p = argparse.ArgumentParser(
        description="Measure particle-steps/s of PySPH's rubber-rings "
                    "example (%s, 17,592 particles, EPEC integrator = 2 "
                    "evaluations/step) with OpenMP. This is the baseline "
                    "for hydrosph's rings benchmark (target: >= 3x). "
                    "Installs PySPH into its own venv on first use."
                    % EXAMPLE,
        epilog="Timing excludes PySPH's kernel generation/compilation: it "
               "is PySPH's own 'Run took' (cpu_time in rings.info, wall "
               "time of solver.solve()). The median over --repeats runs "
               "is reported.")
    p.add_argument("--venv", default=DEFAULT_VENV,
                   help="virtual environment holding PySPH; created and "
                        "populated if missing (default: %(default)s)")
    p.add_argument("--python", default=sys.executable,
                   help="interpreter used to create the venv "
                        "(default: this one, %(default)s)")
    p.add_argument("--pysph-version", default=PYSPH_VERSION,
                   help="PySPH version to install (default: %(default)s)")
    p.add_argument("--no-install", action="store_true",
                   help="fail instead of creating/installing the venv")
    p.add_argument("--install-only", action="store_true",
                   help="install PySPH, print versions and exit")
    p.add_argument("--threads", default="2",
                   help="comma-separated OMP_NUM_THREADS values to measure, "
                        "e.g. 1,2 (default: %(default)s)")
    p.add_argument("--steps", type=int, default=1500,
                   help="time steps per run, passed as --max-steps; "
                        "~100 s/run on 2 cores (default: %(default)s; the "
                        "example's own tf=5e-5 s is 5000 steps, the rings "
                        "touch after ~420)")
    p.add_argument("--repeats", type=int, default=3,
                   help="timed runs per thread count; median reported "
                        "(default: %(default)s)")
    p.add_argument("--no-warmup", action="store_true",
                   help="skip the short untimed warm-up run that compiles "
                        "and caches PySPH's kernels")
    p.add_argument("--keep-output", metavar="DIR",
                   help="keep PySPH's output dirs under DIR (for debugging)")
    p.add_argument("--pysph-arg", action="append", default=[],
                   metavar="ARG",
                   help="extra argument passed to the example "
                        "(repeatable), e.g. --pysph-arg=--nnps=sfc")
    p.add_argument("--wait-idle", type=float, default=120.0, metavar="S",
                   help="before each timed run wait up to S seconds until "
                        "other processes use < --idle-load cores (0: don't "
                        "wait; default: %(default)s)")
    p.add_argument("--idle-load", type=float, default=0.2, metavar="CORES",
                   help="threshold for --wait-idle (default: %(default)s)")
    p.add_argument("--retries", type=int, default=2, metavar="N",
                   help="re-run a timed run up to N times (per thread "
                        "count) when other processes used > --idle-load "
                        "cores during it; discarded runs are listed "
                        "(default: %(default)s)")
    p.add_argument("--json", action="store_true",
                   help="also print one JSON line with all results")
    args = p.parse_args(argv)

    venv = os.path.abspath(os.path.expanduser(args.venv))
    threads = [int(t) for t in args.threads.split(",") if t.strip()]
    if args.steps < 1 or args.repeats < 1 or not threads:
        p.error("--steps, --repeats and --threads must be positive")
    build_log = os.path.join(tempfile.gettempdir(), "pysph_build.log")
    py = ensure_pysph(venv, args.python, args.pysph_version,
                      not args.no_install, build_log)
    versions = package_versions(py)
    if args.install_only:
        print(json.dumps({"venv": venv, "versions": versions}))
        return 0

    def keep(tag):
        if not args.keep_output:
            return None
        d = os.path.join(os.path.abspath(args.keep_output), tag)
        os.makedirs(d, exist_ok=True)
        return d

    if not args.no_warmup:
        log("warm-up run (compiles/caches kernels, untimed)")
        w = run_once(py, threads[0], 2, args.pysph_arg, keep("warmup"))
        log("warm-up setup took %.1f s" % (w["setup_seconds"] or -1))

    results = []
    for nt in threads:
        runs, discarded, retries = [], [], args.retries
        i = 0
        while i < args.repeats:
            wait_for_idle(args.wait_idle, args.idle_load)
            r = run_once(py, nt, args.steps, args.pysph_arg,
                         keep("t%d_r%d" % (nt, i)))
            if r["steps"] != args.steps:
                log("WARNING: PySPH did %d steps, not %d (tf reached?)"
                    % (r["steps"], args.steps))
            r["psps"] = r["particles"] * r["steps"] / r["seconds"]
            log("threads=%d run %d/%d: %d steps in %.2f s -> %.4g "
                "particle-steps/s (own %.2f cores, others %.2f cores)"
                % (nt, i + 1, args.repeats, r["steps"], r["seconds"],
                   r["psps"], r["cores_used"], r["foreign_load_cores"] or 0))
            if (r["foreign_load_cores"] or 0) > args.idle_load:
                if retries > 0:
                    retries -= 1
                    discarded.append(round(r["seconds"], 4))
                    log("other processes used %.2f cores during this run; "
                        "discarding it and re-running"
                        % r["foreign_load_cores"])
                    continue
                log("WARNING: other processes used %.2f cores during this "
                    "run; its time is inflated (no retries left)"
                    % r["foreign_load_cores"])
            runs.append(r)
            i += 1
        med = statistics.median(r["seconds"] for r in runs)
        best = min(r["seconds"] for r in runs)
        first = runs[0]
        results.append({
            "threads": nt,
            "particles": first["particles"],
            "steps": first["steps"],
            "seconds_median": med,
            "seconds_min": best,
            "seconds_all": [round(r["seconds"], 4) for r in runs],
            "particle_steps_per_s": first["particles"] * first["steps"] / med,
            "particle_steps_per_s_best":
                first["particles"] * first["steps"] / best,
            "foreign_load_cores_all": [
                None if r["foreign_load_cores"] is None
                else round(r["foreign_load_cores"], 3) for r in runs],
            "cores_used_all": [round(r["cores_used"], 3) for r in runs],
            "discarded_contended_seconds": discarded,
            "evaluations_per_step": 2,
            "integrator": first["integrator"],
            "kernel": first["kernel"],
            "nnps": first["nnps"],
        })

    print("PySPH %s rings example (%s), %s, Python %s, numpy %s, cython %s, "
          "compyle %s" % (versions.get("pysph"), EXAMPLE,
                          results[0]["integrator"], versions.get("python"),
                          versions.get("numpy"), versions.get("cython"),
                          versions.get("compyle")))
    print("integrator: EPEC (2 evaluations/step); kernel: %s; nnps: %s; "
          "backend: cython+OpenMP; host: %s, %s CPUs"
          % (results[0]["kernel"], results[0]["nnps"], platform.node(),
             os.cpu_count()))
    hdr = "%-7s %9s %6s %9s %11s %11s  %s" % (
        "threads", "particles", "steps", "median_s", "Mpst/s(med)",
        "Mpst/s(best)", "runs_s [others' load, cores]")
    print(hdr)
    print("-" * len(hdr))
    for r in results:
        runs_txt = ", ".join(
            "%.2f [%s]" % (t, "?" if f is None else "%.2f" % f)
            for t, f in zip(r["seconds_all"], r["foreign_load_cores_all"]))
        print("%-7d %9d %6d %9.2f %11.4f %11.4f  %s"
              % (r["threads"], r["particles"], r["steps"],
                 r["seconds_median"], r["particle_steps_per_s"] / 1e6,
                 r["particle_steps_per_s_best"] / 1e6, runs_txt))
    print("Mpst/s = million particle-steps per second "
          "(particles x steps / stepping wall time, compile excluded)")
    if args.json:
        print(json.dumps({
            "benchmark": "pysph_rings",
            "example": EXAMPLE,
            "pysph_version": versions.get("pysph"),
            "integrator": "EPECIntegrator",
            "evaluations_per_step": 2,
            "versions": versions,
            "cpu_count": os.cpu_count(),
            "repeats": args.repeats,
            "results": results,
        }))
    return 0


if __name__ == "__main__":
    sys.exit(main())
