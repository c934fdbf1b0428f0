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

import os
import sys
import threading
import time as _time
from dataclasses import dataclass
from pathlib import Path

from ..runs.checkpoint import config_differences
from ..errors import ConfigError, HydrosphError, InputError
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


def make_client(scheduler: str | None, workers: int | None, threads_per_run: int):
    """A client of an existing scheduler, or of a new LocalCluster of worker processes (one run
    per worker, ``workers`` of them, default: cores // threads_per_run)."""
    from distributed import Client, LocalCluster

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
              registry=None):
    """Run every variant that is not complete yet and combine all of them.

    Returns ``(dataset, records)``: the combined result (also ``DIR/study.nc``) and one
    :class:`hydrosph.studies.studyresult.VariantRecord` per variant. Raises KeyboardInterrupt after
    stopping the cluster when interrupted (finished variants keep their outputs)."""
    from .studyresult import VariantRecord, combine

    out_dir = Path(out_dir)
    if not out_dir.parent.is_dir():
        raise InputError(f"-o {out_dir}: its folder {out_dir.parent} does not exist")
    if out_dir.exists() and not out_dir.is_dir():
        raise InputError(f"-o {out_dir}: a file, not a folder; give a folder for the study")
    check_variants(study, registry)
    actions = plan_outputs(study, out_dir)   # before anything is created or run
    out_dir.mkdir(exist_ok=True)
    results = {n: {"name": n, "status": "completed", "error": None, "wall_time_s": None}
               for n, a in actions.items() if a == "done"}
    todo = [n for n, a in actions.items() if a != "done"]
    if todo:
        client, cluster = make_client(scheduler, workers, threads_per_run)
        try:
            futures = submit(client, study, out_dir, actions, threads_per_run)
            results.update(watch(client, futures, study, out_dir, progress))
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
                if progress and results[name]["status"] != "completed":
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
        for f in futures.values():
            f.cancel()
        done = sum(r["status"] == "completed" for r in results.values())
        _say(f"study stopped: {done} variants complete (kept); run the same command again to "
             f"continue - stopped variants resume from their checkpoints")
        raise
    if progress:
        _say(progress_line(client, futures, pending, results, out_dir, t_end))
    return results


def _result_of(name: str, fut) -> dict:
    try:
        return fut.result()
    except Exception as exc:  # the task itself crashed (e.g. its worker died too often)
        return {"name": name, "status": "failed", "error": f"{type(exc).__name__}: {exc}",
                "wall_time_s": None}


def progress_line(client, futures: dict, pending: set, results: dict, out_dir: Path,
                  t_end: dict) -> str:
    """``study: 3 done, 1 failed, 2 running (a t=0.05/0.2 s, b -), 4 queued``."""
    running = [n for n in pending if lock_holder(RunFiles(out_dir / f"{n}.nc").lock) is not None]
    shown = []
    for n in sorted(running):
        t = variant_time(out_dir / f"{n}.nc")
        shown.append(f"{n} t={t:.3g}/{t_end[n]:g} s" if t is not None else f"{n} starting")
    done = sum(r["status"] == "completed" for r in results.values())
    failed = len(results) - done
    return (f"study: {done} done, {failed} failed, {len(running)} running"
            + (f" ({'; '.join(shown)})" if shown else "") + f", {len(pending) - len(running)} queued")
