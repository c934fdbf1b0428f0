"""Running a study on Dask distributed: one task per variant, one output file each.

:func:`run_study` checks every variant before anything runs (config and preflight), decides per
variant what its output in ``DIR`` allows (complete: skip; stopped with a checkpoint: resume;
stopped without one or absent: start; made from another config: refuse, so results are never
mixed), submits the rest to a Dask cluster - a :class:`distributed.LocalCluster` of worker
processes sized to the machine by default, or an existing scheduler - shows the progress, and
combines what the variants wrote into ``DIR/study.nc`` and its tables.

A task runs in a worker process: the run's numba threads are ``threads_per_run``, set with
``numba.set_num_threads`` in the task (the worker's ``NUMBA_NUM_THREADS`` is never changed: numba
refuses a change once its pool runs, and a worker may have started it before the task, e.g.
while importing hydrosph from the cache; issue 20); a variant
that fails is recorded with its error and does not stop the others; a worker that dies during a
task has the task run again by Dask on another worker, which continues the variant from its
last checkpoint (the output lock dies with the process).
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import os
import sys
import threading
import time as _time
from dataclasses import dataclass
from pathlib import Path

from ..runs.checkpoint import config_differences
from ..errors import ConfigError, HydrosphError, InputError, RunError, RunInterrupted
from ..pluginmanager import registry_or_default
from ..runs.runfiles import RunFiles, lock_holder
from .study import Study

#: how often the progress display looks at the running variants' outputs [s]
POLL_S = 2.0
QUIET_S = 60.0  # an unchanged progress line is repeated this often [s]
#: set by the CLI's signal handler (Ctrl-C, SIGTERM, SIGHUP) as well as raising KeyboardInterrupt:
#: an interrupt raised inside dask's own code can be swallowed there, the flag is not
STOP = threading.Event()


@dataclass
class Task:
    """What a worker needs to run one variant (all picklable)."""

    name: str
    config: dict          # the variant's resolved config
    out: str
    resume: bool
    overwrite: bool
    threads: int
    unsafe_dx: bool
    unsafe_dt: bool


def run_variant(task: Task) -> dict:
    """Run one variant in a worker; never raises for a failed run (the error is returned)."""
    import hydrosph

    files = RunFiles(Path(task.out))
    out, partial = files.out, files.partial
    t0 = _time.perf_counter()
    if out.exists() and not partial.exists():  # a rerun of a task that had completed
        with hydrosph.open_run(out) as ds:
            if ds.attrs.get("status") == "completed":
                return {"name": task.name, "status": "completed", "error": None,
                        "wall_time_s": _time.perf_counter() - t0}
    resume = task.resume or (partial.exists() and files.checkpoint.exists())
    try:   # a rerun by Dask after a worker died continues from the checkpoint
        cfg = hydrosph.load_config(dict(task.config, threads=task.threads))
        ds = hydrosph.run(cfg, out=out, resume=resume, overwrite=task.overwrite or (
            partial.exists() and not resume), progress=False, unsafe_dx=task.unsafe_dx,
            unsafe_dt=task.unsafe_dt)
        status, error = ds.attrs.get("status", "completed"), None
        ds.close()
    except RunInterrupted:  # the study was stopped (its stop file): resumable, not failed
        status, error = "stopped", None
    except Exception as exc:  # a failed variant is a result, not a reason to stop the study
        status, error = "failed", f"{type(exc).__name__}: {exc}"
    return {"name": task.name, "status": status, "error": error,
            "wall_time_s": _time.perf_counter() - t0}


def plan_outputs(study: Study, out_dir: Path) -> dict[str, str]:
    """Per variant: 'done' (complete, same config), 'resume' (stopped, with a checkpoint) or
    'start'. A variant output made from another config is refused, naming the difference."""
    import hydrosph

    actions = {}
    for v in study.variants:
        files = RunFiles(out_dir / f"{v.name}.nc")
        out, partial = files.out, files.partial
        existing = out if out.exists() else partial if partial.exists() else None
        if existing is None:
            actions[v.name] = "start"
            continue
        with hydrosph.open_run(existing) as ds:
            import yaml

            stored, status = yaml.safe_load(ds.attrs["config"]), ds.attrs.get("status")
        diff = [d for d in config_differences(stored, v.config.model_dump(mode="json"))
                if d != "threads"]
        if diff:
            raise InputError(f"{existing} was made with another config than variant "
                             f"'{v.name}' has now (differs in {', '.join(diff[:5])}): the base "
                             f"config or the study changed; remove the old outputs or choose "
                             f"another -o folder, so results are not mixed")
        done = existing == out and status == "completed"
        actions[v.name] = "done" if done else "resume" if files.checkpoint.exists() else "start"
    return actions


def check_variants(study: Study, registry=None) -> None:
    """The preflight of every variant (estimates, dt, resolution, memory), before any runs."""
    from ..runs.preflight import preflight

    for v in study.variants:
        try:
            preflight(v.config, registry_or_default(registry), unsafe_dx=study.spec.unsafe_dx,
                      unsafe_dt=study.spec.unsafe_dt)
        except HydrosphError as exc:
            raise ConfigError(f"variant '{v.name}': {exc}") from None


#: a study folder's identity: the study that writes there (name, file, variants)
IDENTITY = "study.json"


def check_options(workers, threads_per_run, scheduler) -> None:
    """The cluster options, before anything starts: whole numbers from 1 (``workers`` only for
    a local cluster), a scheduler address of the form tcp://HOST:PORT."""
    for name, value in (("--workers", workers), ("--threads-per-run", threads_per_run)):
        if value is not None and (isinstance(value, bool) or not isinstance(value, int)
                                  or value < 1):
            raise InputError(f"{name} {value!r}: give a whole number from 1 (or leave "
                             f"{name} out for the default)")
    cores = os.cpu_count() or 1
    if threads_per_run > cores and scheduler is None:
        raise InputError(f"--threads-per-run {threads_per_run}: this machine has {cores} "
                         f"cores; give at most {cores}")
    if scheduler is not None:
        if workers is not None:
            raise InputError("--workers sizes the local cluster; with --scheduler the workers "
                             "are the ones started with `dask worker` (leave --workers out)")
        check_address(scheduler)


def check_address(address: str) -> None:
    """A Dask scheduler address: ``tcp://HOST:PORT`` (or ``tls://``, ``inproc://``)."""
    from urllib.parse import urlsplit

    try:
        parts = urlsplit(address)
        port = parts.port
    except ValueError:
        parts, port = None, None
    ok = parts is not None and parts.scheme in ("tcp", "tls", "inproc") and (
        parts.scheme == "inproc" or (parts.hostname and port))
    if not ok:
        raise InputError(f"--scheduler {address!r}: not a scheduler address; give it as "
                         f"tcp://HOST:PORT, e.g. tcp://127.0.0.1:8786 (what `dask scheduler` "
                         f"prints)")


def _identity(study: Study) -> dict:
    return {"study": study.path.stem, "file": str(study.path.resolve()),
            "variants": [v.name for v in study.variants]}


def other_study(study: Study, out_dir: Path) -> str | None:
    """What names the other study whose results ``out_dir`` holds, or None (an empty or new
    folder, or this study's: the same study file name; a study from before study.json was
    written is recognised by its variants in study.nc)."""
    import json

    ident = out_dir / IDENTITY
    if ident.is_file():
        try:
            held = json.loads(ident.read_text())
            name = held["study"]
        except (OSError, ValueError, KeyError, TypeError):
            return f"{ident} is not a study identity hydrosph wrote"
        return None if name == study.path.stem else (
            f"'{name}', variants {', '.join(held.get('variants', []))}")
    from .studyresult import STUDY_FILE

    combined = out_dir / STUDY_FILE
    if combined.is_file():
        try:
            import netCDF4

            with netCDF4.Dataset(combined) as nc:
                names = [str(n) for n in nc["variant"][:]]
        except Exception:  # unreadable: not this study's to replace either
            return f"{combined}, unreadable"
        mine = {v.name for v in study.variants}
        return None if set(names) <= mine else f"variants {', '.join(names)} in {STUDY_FILE}"
    return None


def remove_study(out_dir: Path) -> None:
    """The files of the study in ``out_dir`` (--overwrite): its variants' outputs, partial
    outputs, checkpoints and locks, the combined result, the tables, the plots, the identity."""
    import json
    import shutil

    from .studyresult import METRICS_CSV, METRICS_MD, PLOT_DIR, STUDY_FILE

    names = []
    try:
        names = json.loads((out_dir / IDENTITY).read_text()).get("variants", [])
    except (OSError, ValueError, AttributeError):
        pass
    for name in names:
        f = RunFiles(out_dir / f"{name}.nc")
        if lock_holder(f.lock) is not None:
            raise InputError(f"--overwrite: variant {name} of the study in {out_dir} is still "
                             f"running ({lock_holder(f.lock)}); stop it first")
        for path in (f.out, f.partial, f.checkpoint, f.lock):
            path.unlink(missing_ok=True)
    for name in (STUDY_FILE, METRICS_MD, METRICS_CSV, IDENTITY):
        (out_dir / name).unlink(missing_ok=True)
    shutil.rmtree(out_dir / PLOT_DIR, ignore_errors=True)


def write_identity(study: Study, out_dir: Path) -> None:
    """``DIR/study.json``: which study writes here (written atomically)."""
    import json

    path = out_dir / IDENTITY
    tmp = path.with_name(path.name + f".{os.getpid()}.tmp")
    tmp.write_text(json.dumps(_identity(study), indent=1) + "\n")
    os.replace(tmp, path)


def make_client(scheduler: str | None, workers: int | None, threads_per_run: int):
    """A client of an existing scheduler, or of a new LocalCluster of worker processes (one run
    per worker, ``workers`` of them, default: cores // threads_per_run)."""
    from distributed import Client, LocalCluster

    import logging

    # the client's own report of a lost scheduler is a traceback per reconnection attempt;
    # the study says it in one line (scheduler_lost)
    logging.getLogger("distributed.client").setLevel(logging.CRITICAL)
    if scheduler:
        try:
            return Client(scheduler, timeout="20s"), None
        except (OSError, TimeoutError) as exc:
            raise InputError(f"--scheduler {scheduler}: cannot connect ({exc}); start it with "
                             f"`dask scheduler` and give its address, e.g. "
                             f"tcp://127.0.0.1:8786") from None
    n = workers or max(1, (os.cpu_count() or 1) // threads_per_run)
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                           dashboard_address=":0", worker_dashboard_address=None)
    return Client(cluster), cluster


def submit(client, study: Study, out_dir: Path, actions: dict, threads: int) -> dict:
    """One future per variant to run (pure=False: a rerun of the study is a new task)."""
    futures = {}
    for v in study.variants:
        if actions[v.name] == "done":
            continue
        task = Task(v.name, v.config.model_dump(mode="json"), str(out_dir / f"{v.name}.nc"),
                    actions[v.name] == "resume", False, threads, study.spec.unsafe_dx,
                    study.spec.unsafe_dt)
        futures[v.name] = client.submit(run_variant, task, key=f"hydrosph-{v.name}-{id(task)}",
                                        pure=False, retries=0)
    return futures


def variant_time(path: Path) -> float | None:
    """The simulated time a running variant has reached: its last frame or, later, its last
    probe sample (None before either)."""
    try:
        import netCDF4

        with netCDF4.Dataset(RunFiles(path).partial) as ds:
            times = [float(ds[axis][n - 1]) for axis, count in (("time", "frames_written"), (
                "probe_time", "probe_samples_written")) if (n := int(ds[count][...]))]
            return max(times) if times else None
    except Exception:  # not there yet, or being created: no time to show
        return None


def _say(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


def run_study(study: Study, out_dir: Path, *, workers: int | None = None, threads_per_run: int = 1,
              scheduler: str | None = None, plot: bool = False, progress: bool = True,
              registry=None, overwrite: bool = False):
    """Run every variant that is not complete yet and combine all of them.

    Returns ``(dataset, records)``: the combined result (also ``DIR/study.nc``) and one
    :class:`hydrosph.studies.studyresult.VariantRecord` per variant. Raises KeyboardInterrupt after
    stopping the cluster when interrupted (finished variants keep their outputs).

    ``DIR`` is the study's: a folder holding another study's results is refused (its
    identity, ``DIR/study.json``); ``overwrite`` removes that study's files first."""
    from .studyresult import VariantRecord, combine

    out_dir = Path(out_dir)
    check_options(workers, threads_per_run, scheduler)
    if not out_dir.parent.is_dir():
        raise InputError(f"-o {out_dir}: its folder {out_dir.parent} does not exist")
    if out_dir.exists() and not out_dir.is_dir():
        raise InputError(f"-o {out_dir}: a file, not a folder; give a folder for the study")
    check_variants(study, registry)
    other = other_study(study, out_dir)
    if other is not None and not overwrite:
        raise InputError(f"-o {out_dir} holds the results of another study ({other}); choose "
                         f"another folder, or pass --overwrite to remove them and run "
                         f"{study.path.name} there")
    if other is not None:
        remove_study(out_dir)
    actions = plan_outputs(study, out_dir)   # before anything is created or run
    out_dir.mkdir(exist_ok=True)
    write_identity(study, out_dir)
    results = {n: {"name": n, "status": "completed", "error": None, "wall_time_s": None}
               for n, a in actions.items() if a == "done"}
    todo = [n for n, a in actions.items() if a != "done"]
    if todo:
        client, cluster = make_client(scheduler, workers, threads_per_run)
        try:
            futures = submit(client, study, out_dir, actions, threads_per_run)
            results.update(watch(client, futures, study, out_dir, progress))
            if any(r["status"] == "lost" for r in results.values()):
                raise scheduler_lost(results, out_dir, scheduler)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    records = [VariantRecord(v.name, v.overrides, v.coords, out_dir / f"{v.name}.nc",
                             results[v.name]["status"], _wall(out_dir / f"{v.name}.nc",
                                                              results[v.name]),
                             results[v.name]["error"]) for v in study.variants]
    return combine(records, out_dir, registry=registry, plot=plot), records


def _wall(path: Path, result: dict) -> float | None:
    """The run's own wall time (recorded in its output), else the task's."""
    try:
        import hydrosph

        with hydrosph.open_run(path) as ds:
            return float(ds.attrs["wall_time_s"])
    except Exception:  # no output, or no wall time recorded: the task's time
        return result.get("wall_time_s")


def watch(client, futures: dict, study: Study, out_dir: Path, progress: bool) -> dict:
    """Wait for the futures, showing done / running / failed / queued and the running
    variants' simulated time; Ctrl-C cancels what is left (finished outputs are kept)."""
    t_end = {v.name: v.config.time.t_end for v in study.variants}
    results, last, shown = {}, 0.0, (None, 0.0)
    pending = set(futures)
    try:
        while pending:
            if STOP.is_set():
                raise KeyboardInterrupt
            for name in [n for n in pending if futures[n].done()]:
                results[name] = _result_of(name, futures[name])
                pending.discard(name)
                if progress and results[name]["status"] not in ("completed", "lost"):
                    _say(f"study: variant {name} {results[name]['status']}: "
                         f"{results[name]['error']}")
            now = _time.monotonic()
            if progress and now - last >= POLL_S:
                line = progress_line(client, futures, pending, results, out_dir, t_end)
                if line != shown[0] or now - shown[1] >= QUIET_S:  # changes, and a heartbeat
                    _say(line)
                    shown = (line, now)
                last = now
            if pending:
                _time.sleep(0.2)
    except KeyboardInterrupt:
        stop_running(futures, pending, out_dir)
        done = sum(r["status"] == "completed" for r in results.values())
        left = [n for n in pending if lock_holder(RunFiles(out_dir / f"{n}.nc").lock)]
        _say(f"study stopped: {done} variants complete (kept); run the same command again to "
             f"continue - stopped variants resume from their checkpoints"
             + (f"; still running on their workers (stop files not seen in {STOP_WAIT_S:g} s): "
                f"{', '.join(sorted(left))}" if left else ""))
        raise
    if progress:
        _say(progress_line(client, futures, pending, results, out_dir, t_end))
    return results


#: how long a stopped study waits for its running variants to write their checkpoints [s]
STOP_WAIT_S = 60.0


def stop_running(futures: dict, pending: set, out_dir: Path) -> None:
    """Stop a study's variants wherever they run: queued ones are cancelled, running ones are
    asked to stop through their stop file (``OUT.stop``; a worker of an external scheduler is
    not the client's process to kill), which they see within a second and answer with a
    checkpoint; waits up to ``STOP_WAIT_S`` for their locks to be released. A second Ctrl-C
    ends the wait."""
    for name in pending:
        futures[name].cancel()
    asked = []
    for name in pending:
        files = RunFiles(out_dir / f"{name}.nc")
        if lock_holder(files.lock) is not None:
            files.stop.touch()
            asked.append(files)
    if asked:
        _say(f"study: stopping {len(asked)} running variants at their next step (they write "
             f"a checkpoint; Ctrl-C again not to wait)")
    t0 = _time.monotonic()
    try:
        while asked and _time.monotonic() - t0 < STOP_WAIT_S:
            asked = [f for f in asked if lock_holder(f.lock) is not None]
            _time.sleep(0.2)
    except KeyboardInterrupt:
        pass


def _result_of(name: str, fut) -> dict:
    if fut.status == "cancelled":  # not by us (that is Ctrl-C): the scheduler went away
        return {"name": name, "status": "lost", "error": None, "wall_time_s": None}
    try:
        return fut.result()
    except Exception as exc:  # the task itself crashed (e.g. its worker died too often)
        if isinstance(exc, _CANCELLED):
            return {"name": name, "status": "lost", "error": None, "wall_time_s": None}
        return {"name": name, "status": "failed", "error": f"{type(exc).__name__}: {exc}",
                "wall_time_s": None}


#: what a future of a scheduler that went away raises (dask's CancelledError is one of them)
_CANCELLED = (asyncio.CancelledError, concurrent.futures.CancelledError)


def scheduler_lost(results: dict, out_dir: Path, scheduler: str | None) -> RunError:
    """The error of a study whose scheduler went away: what each variant's files say of it
    (complete, still running on a worker, stopped with a checkpoint, not started); nothing is
    combined, since runs may still be going on."""
    import hydrosph

    state: dict[str, list[str]] = {}
    for name, r in results.items():
        files = RunFiles(out_dir / f"{name}.nc")
        if r["status"] == "completed":
            what = "complete"
        elif lock_holder(files.lock) is not None:
            what = "still running on a worker"
        elif files.out.exists():
            try:
                with hydrosph.open_run(files.out) as ds:
                    done = ds.attrs.get("status") == "completed"
            except HydrosphError:
                done = False
            what = "complete" if done else "stopped"
        elif files.partial.exists():
            what = "stopped, resumable" if files.checkpoint.exists() else "stopped"
        else:
            what = "not started"
        state.setdefault(what, []).append(name)
    told = "; ".join(f"{len(v)} {k} ({', '.join(sorted(v))})" for k, v in state.items())
    return RunError(f"the Dask scheduler{' at ' + scheduler if scheduler else ''} went away "
                    f"during the study: {told}. study.nc and the tables are not written while "
                    f"runs may still go on; start the scheduler again and run the same "
                    f"command: complete variants are kept, stopped ones resume from their "
                    f"checkpoints")


def progress_line(client, futures: dict, pending: set, results: dict, out_dir: Path,
                  t_end: dict) -> str:
    """``study: 3 done, 1 failed, 2 running (a t=0.05/0.2 s, b -), 4 queued`` (and ``N lost
    with the scheduler`` once a scheduler went away: not failed, their files say more)."""
    running = [n for n in pending if lock_holder(RunFiles(out_dir / f"{n}.nc").lock) is not None]
    shown = []
    for n in sorted(running):
        t = variant_time(out_dir / f"{n}.nc")
        shown.append(f"{n} t={t:.3g}/{t_end[n]:g} s" if t is not None else f"{n} starting")
    done = sum(r["status"] == "completed" for r in results.values())
    lost = sum(r["status"] == "lost" for r in results.values())
    failed = len(results) - done - lost
    return (f"study: {done} done, {failed} failed, " + (f"{lost} lost with the scheduler, "
                                                        if lost else "") + f"{len(running)} running"
            + (f" ({'; '.join(shown)})" if shown else "") + f", {len(pending) - len(running)} queued")
