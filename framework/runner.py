"""The time loop: steps, output frames, probes, progress bar, observer hooks."""

from __future__ import annotations

import math
import sys
import tempfile
import time as _time
from pathlib import Path

import numpy as np

from .errors import RunError
from .output import OutputWriter, check_output_path
from .simulation import Simulation, hook_has_impls


class _Progress:
    """A rich progress bar (``True``), plain log lines every ``LINE_EVERY`` s of wall time for
    logs and batch jobs (``"lines"``), or nothing (``False``)."""

    LINE_EVERY = 30.0

    def __init__(self, mode, t_end: float):
        self.mode = "lines" if mode == "lines" else ("bar" if mode else None)
        self.enabled = self.mode is not None
        self.t_end = t_end
        self.last = _time.perf_counter() if self.mode == "lines" else 0.0
        if self.mode == "bar":
            from rich.console import Console
            from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

            self.bar = Progress(
                TextColumn("[bold]hydrosph[/]"), BarColumn(),
                TextColumn("t = {task.fields[t]:.4g} / {task.fields[t_end]:.4g} s"),
                TextColumn("{task.fields[sps]:.0f} steps/s"),
                TextColumn("ETA"), TimeRemainingColumn(), transient=False,
                console=Console(stderr=True))
            self.bar.start()
            self.task = self.bar.add_task("run", total=t_end, t=0.0, t_end=t_end, sps=0.0)

    def update(self, t: float, sps: float, force: bool = False, wall: float = 0.0) -> None:
        if not self.enabled:
            return
        now = _time.perf_counter()
        if self.mode == "bar":
            if force or now - self.last > 0.25:
                self.bar.update(self.task, completed=min(t, self.t_end), t=t, sps=sps)
                self.last = now
        elif force or now - self.last >= self.LINE_EVERY:
            frac = min(t / self.t_end, 1.0) if self.t_end > 0 else 1.0
            eta = wall * (1 - frac) / frac if frac > 0 else float("nan")
            print(f"hydrosph: t = {t:.4g} / {self.t_end:.4g} s ({100 * frac:.1f} %), "
                  f"{sps:.0f} steps/s, wall {wall / 60:.1f} min, ETA {eta / 60:.1f} min",
                  file=sys.stderr, flush=True)
            self.last = now

    def close(self) -> None:
        if self.mode == "bar":
            self.bar.stop()


def run_simulation(config, out=None, bodies=None, overwrite=False, progress=None, registry=None,
                   plugin_manager=None):
    import xarray as xr

    from . import __version__

    tmpdir = None
    if out is None:
        tmpdir = tempfile.TemporaryDirectory(prefix="hydrosph-")
        path = Path(tmpdir.name) / "run.nc"
    else:
        path = Path(out)
        check_output_path(path, overwrite)
    if registry is None:
        from .pluginmanager import default_registry

        plugin_manager, registry = default_registry()
    sim = Simulation(config, bodies=bodies, registry=registry, plugin_manager=plugin_manager)
    tc = config.time
    if tc.dt is not None:
        limit = sim.stable_dt()
        if tc.dt > limit / tc.cfl:
            print(f"warning: time.dt = {tc.dt:g} s exceeds the acoustic limit h/(c+|v|) = "
                  f"{limit / tc.cfl:.3g} s; the run will likely be unstable", file=sys.stderr)
    writer = OutputWriter(path, sim, __version__,
                          f"{tc.dt:g}" if tc.dt is not None else f"adaptive (cfl={tc.cfl:g})")
    if progress is None:
        progress = sys.stderr.isatty()
    bar = _Progress(progress, tc.t_end)
    pm = sim.pm
    step_hook = hook_has_impls(pm, "hydrosph_step_end")
    if pm is not None:
        pm.hook.hydrosph_run_start(simulation=sim)
    status = "failed"
    wall0 = _time.perf_counter()
    probe_t: list[float] = []
    probe_x: list[np.ndarray] = []
    probe_g: list[np.ndarray] = []
    every = config.output.every
    probe_every = config.output.probe_every
    try:
        next_frame = 0.0
        next_probe = 0.0
        dt_fixed = tc.dt
        nsteps = None if dt_fixed is None else max(1, math.ceil(tc.t_end / dt_fixed - 1e-9))
        while True:
            t = sim.t
            eps = 0.5 * (dt_fixed if dt_fixed else sim.stable_dt())
            if t >= next_frame - eps:
                if not sim.rates_current:
                    sim.evaluate()
                sim.refresh_state()  # pressure from the density being written
                sim.check_finite()
                writer.write_frame(t)
                writer.write_probes(probe_t, probe_x, probe_g)
                probe_t, probe_x, probe_g = [], [], []
                writer.sync()
                if pm is not None:
                    pm.hook.hydrosph_output_written(simulation=sim, path=writer.tmp, time=t)
                next_frame = (round(t / every) + 1) * every
            if probe_every is None or t >= next_probe - eps:
                probe_t.append(t)
                probe_x.append(sim.probe_positions())
                probe_g.append(sim.gauge_levels())
                if probe_every is not None:
                    next_probe = (round(t / probe_every) + 1) * probe_every
            done = (nsteps is not None and sim.step_count >= nsteps) or t >= tc.t_end * (1 - 1e-12)
            if done or (tc.max_steps is not None and sim.step_count >= tc.max_steps):
                break
            if dt_fixed is not None:
                sim.step(dt_fixed)
                sim.t = sim.step_count * dt_fixed
            else:
                dt = min(sim.stable_dt(), tc.t_end - t)
                sim.step(dt)
                sim.t = t + dt
            sim.check_speed()
            if step_hook:
                pm.hook.hydrosph_step_end(simulation=sim, step=sim.step_count, time=sim.t)
            wall = _time.perf_counter() - wall0
            bar.update(sim.t, sim.step_count / max(wall, 1e-9), wall=wall)
        writer.write_probes(probe_t, probe_x, probe_g)
        sim.check_finite()
        status = "completed"
    except KeyboardInterrupt:
        status = "interrupted"
        raise
    except RunError:
        raise
    except Exception as exc:
        raise RunError(f"run failed at t = {sim.t:.6g} s (step {sim.step_count}): "
                       f"{type(exc).__name__}: {exc}") from exc
    finally:
        wall = _time.perf_counter() - wall0
        bar.update(sim.t, sim.step_count / max(wall, 1e-9), force=True, wall=wall)
        bar.close()
        writer.close(status, wall_time_s=wall, steps=sim.step_count, t_final=sim.t,
                     neighbour_builds=sim.nl.builds)
        sim.wall_time = wall
        if pm is not None:
            pm.hook.hydrosph_run_end(simulation=sim, path=writer.final, status=status)
    if tmpdir is not None:
        ds = xr.load_dataset(path)
        tmpdir.cleanup()
    else:
        ds = xr.open_dataset(path)
    ds.attrs["_simulation_wall_time_s"] = wall
    run_simulation.last_simulation = sim
    return ds
