"""Where a run is: ``hydrosph status OUT[.partial]``.

Reads the output with :func:`hydrosph.runs.output.open_run` (so a running, interrupted or failed
run's ``OUT.partial`` works as well as a finished ``OUT``, and only completely written frames
and probe samples count) and reports the ``status`` attribute, the simulated time the run has
reached (its last frame or, when later, its last probe sample: probes are sampled far more
often than frames) against ``time.t_end`` of the stored config, the frames and probe samples
written, the
particles, the last wall-clock update (a variable ``last_update``, Unix time, when the file has
one, else the file's modification time) and the wall time (attribute ``wall_time_s``) when
recorded.
"""

from __future__ import annotations

import datetime as _dt
import os
import time as _time
from pathlib import Path

import numpy as np

from .runfiles import RunFiles, lock_holder


def _last(ds, name: str) -> float | None:
    """The last value of a coordinate/variable, None when it is absent or empty."""
    if name not in ds.variables or ds[name].size == 0:
        return None
    return float(np.ravel(ds[name].values)[-1])


def _activity(source: Path, status: str) -> str | None:
    """For a file that says ``running``: is a process holding the run's lock? (The lock file
    belongs to ``OUT``; the kernel drops the lock when the process ends, also on kill -9.)"""
    if status != "running":
        return None
    holder = lock_holder(RunFiles(source.with_name(source.name.removesuffix(".partial"))).lock)
    if holder is not None:
        return f"running ({holder})"
    return ("stopped: the file says running but no process writes it (killed?); continue it "
            "with --resume")


def _newer_partial(source: Path) -> str | None:
    """A completed ``OUT`` with an ``OUT.partial`` beside it: a resumed extension."""
    partial = RunFiles(source).partial
    if source.suffix != ".partial" and partial.exists():
        return f"{partial} beside it continues this run (hydrosph status {partial})"
    return None


def run_status(path: str | Path) -> dict:
    """The state of a run's output as a dict (the keys :func:`format_status` prints).

    Parameters
    ----------
    path : path
        ``OUT`` or ``OUT.partial`` (``OUT`` is looked for as ``OUT.partial`` too).

    Returns
    -------
    dict
        ``path`` (the file read), ``status``, ``title``, ``t_last`` (simulated time of the last
        frame [s], None without frames), ``t_probe`` (time of the last probe sample),
        ``t_reached`` (the later of the two: how far the run has got), ``t_end`` [s],
        ``fraction`` (t_reached / t_end), ``frames``, ``probe_samples``,
        ``particles``, ``last_update`` (Unix time), ``last_update_from`` (``"last_update"``
        or ``"mtime"``), ``wall_time_s`` (None when not recorded), ``steps``.

    Raises
    ------
    InputError
        The file is missing or not a hydrosph output.
    """
    import yaml

    from .output import open_run

    ds = open_run(path)
    try:
        source = Path(ds.encoding.get("source") or path)
        cfg = yaml.safe_load(ds.attrs["config"]) or {}
        t_end = (cfg.get("time") or {}).get("t_end")
        t_last, t_probe = _last(ds, "time"), _last(ds, "probe_time")
        known = [t for t in (t_last, t_probe) if t is not None]
        t_reached = max(known) if known else None
        update = _last(ds, "last_update")
        wall = ds.attrs.get("wall_time_s")
        return {
            "path": str(source), "status": str(ds.attrs.get("status", "unknown")),
            "title": str(ds.attrs.get("title", "")), "t_last": t_last, "t_probe": t_probe,
            "t_reached": t_reached, "t_end": float(t_end) if t_end is not None else None,
            "fraction": (t_reached / float(t_end)) if t_reached is not None and t_end else None,
            "frames": int(ds.sizes.get("time", 0)),
            "probe_samples": int(ds.sizes.get("probe_time", 0)),
            "particles": int(ds.sizes.get("particle", 0)),
            "last_update": update if update is not None else os.path.getmtime(source),
            "last_update_from": "last_update" if update is not None else "mtime",
            "wall_time_s": float(wall) if wall is not None else None,
            "steps": int(ds.attrs["steps"]) if "steps" in ds.attrs else None,
            "activity": _activity(source, str(ds.attrs.get("status", ""))),
            "note": _newer_partial(source),
        }
    finally:
        ds.close()


def _ago(seconds: float) -> str:
    seconds = max(seconds, 0.0)
    for unit, size in (("d", 86400), ("h", 3600), ("min", 60)):
        if seconds >= size:
            return f"{seconds / size:.1f} {unit} ago"
    return f"{seconds:.0f} s ago"


def format_status(info: dict, now: float | None = None) -> str:
    """The report of :func:`run_status` as lines of text."""
    now = _time.time() if now is None else now
    reached, frame = info.get("t_reached", info["t_last"]), info["t_last"]
    t = "nothing written yet" if reached is None else f"{reached:.6g} s"
    if reached is not None and frame != reached:  # further than its last frame: say why
        t += (f" (its last probe sample; last frame at {frame:.6g} s)" if frame is not None else
              " (its last probe sample; no frame yet)")
    end = f" of {info['t_end']:.6g} s" if info["t_end"] is not None else ""
    pct = f" ({100 * info['fraction']:.1f} %)" if info["fraction"] is not None else ""
    probes = f"{info['probe_samples']}" + (f" (last at t = {info['t_probe']:.6g} s)"
                                           if info["t_probe"] is not None else "")
    stamp = _dt.datetime.fromtimestamp(info["last_update"]).astimezone()
    source = "" if info["last_update_from"] == "last_update" else " (file modification time)"
    if info["wall_time_s"] is not None:
        wall = f"{info['wall_time_s']:.1f} s" + (f", {info['steps']} steps"
                                                   if info["steps"] is not None else "")
    else:
        wall = "not recorded (written when the run stops)"
    status = info.get("activity") or info["status"]
    rows = [("status", status), ("simulated time", t + end + pct),
            ("frames", str(info["frames"])), ("probe samples", probes),
            ("particles", str(info["particles"])),
            ("last update", f"{stamp:%Y-%m-%d %H:%M:%S %Z}, {_ago(now - info['last_update'])}"
                            f"{source}"),
            ("wall time", wall)] + ([("note", info["note"])] if info.get("note") else [])
    head = f"{info['path']}" + (f": {info['title']}" if info["title"] else "")
    return "\n".join([head] + [f"  {k:15s} {v}" for k, v in rows])
