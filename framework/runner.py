"""A run, top to bottom: :func:`run` sets up a :class:`~hydrosph.simulation.Simulation`, opens
the output, and hands both to the :class:`TimeLoop`, which steps, writes frames and probe
samples, reports progress and calls the observer hooks; then the results are returned as an
``xarray.Dataset``. This is the only module with a time loop.
"""

from __future__ import annotations

import math
import sys
import tempfile
import time as _time
from pathlib import Path

from .diagnostics import check_finite, check_speed
from .errors import RunError
from .output import OutputWriter, check_output_path
from .particles import Body
from .preflight import preflight
from .progress import Progress
from .simulation import Simulation


def run(config, out: str | Path | None = None, bodies: list[Body] | None = None,
        overwrite: bool = False, progress: bool | str | None = None, registry=None,
        plugin_manager=None, *, unsafe_dt: bool = False, unsafe_dx: bool = False,
        memory_budget: int | str | None = None):
    """Run a simulation and return its output as an ``xarray.Dataset``.

    Parameters
    ----------
    config : RunConfig from :func:`hydrosph.load_config` (or a path / dict, loaded for you).
    out : netCDF file to write as the run goes; ``None`` = a temporary file, loaded into memory.
    bodies : user-built bodies (replace the config's case); see :class:`hydrosph.Body`.
    overwrite : replace an existing ``out`` (otherwise an existing file is an error).
    progress : True = a progress bar, ``"lines"`` = a plain progress line on stderr every 30 s
        of wall time (for logs), False = none; default: the bar when stderr is a terminal.
    registry, plugin_manager : from :func:`hydrosph.pluginmanager.make_plugin_manager` /
        ``build_registry`` (default: built-ins + installed entry points); observer hooks of the
        plugin manager's plugins are called.
    unsafe_dt, unsafe_dx, memory_budget : passed to :func:`hydrosph.preflight.preflight`, which
        checks everything before any particle is built: a fixed dt above the stability limit
        and a body under 3 particles across are refused unless allowed here; the memory budget
        (bytes, or e.g. ``"8G"``) defaults to the memory available.
    """
    from . import __version__

    if registry is None:
        from .pluginmanager import default_registry

        plugin_manager, registry = default_registry()
    if not hasattr(config, "enabled_terms"):
        from .config import load_config

        config = load_config(config, registry=registry)
    preflight(config, registry, bodies, out, overwrite=overwrite, unsafe_dt=unsafe_dt,
              unsafe_dx=unsafe_dx, memory_budget=memory_budget)
    path, tmpdir = _output_path(out, overwrite)
    sim = Simulation(config, bodies=bodies, registry=registry, plugin_manager=plugin_manager)
    _warn_if_dt_unstable(sim)
    tc = config.time
    writer = OutputWriter(path, sim, __version__,
                          f"{tc.dt:g}" if tc.dt is not None else f"adaptive (cfl={tc.cfl:g})")
    bar = Progress(sys.stderr.isatty() if progress is None else progress, tc.t_end)
    wall = TimeLoop(sim, writer, bar).run()
    return _result(path, tmpdir, wall)


def _output_path(out, overwrite: bool):
    """(path to write, temporary folder to clean up or None)."""
    if out is None:
        tmpdir = tempfile.TemporaryDirectory(prefix="hydrosph-")
        return Path(tmpdir.name) / "run.nc", tmpdir
    path = Path(out)
    check_output_path(path, overwrite)
    return path, None


def _warn_if_dt_unstable(sim) -> None:
    tc = sim.config.time
    if tc.dt is not None:
        limit = sim.stable_dt()
        if tc.dt > limit / tc.cfl:
            print(f"warning: time.dt = {tc.dt:g} s exceeds the acoustic limit h/(c+|v|) = "
                  f"{limit / tc.cfl:.3g} s; the run will likely be unstable", file=sys.stderr)


def _result(path: Path, tmpdir, wall: float):
    import xarray as xr

    if tmpdir is not None:
        ds = xr.load_dataset(path)
        tmpdir.cleanup()
    else:
        ds = xr.open_dataset(path)
    ds.attrs["_simulation_wall_time_s"] = wall
    return ds


def hook_has_impls(pm, name: str) -> bool:
    return pm is not None and bool(getattr(pm.hook, name).get_hookimpls())


class TimeLoop:
    """Steps a simulation to ``time.t_end``: frames every ``output.every``, probe samples
    every ``output.probe_every`` (or step), observer hooks, progress; closes the output."""

    def __init__(self, sim: Simulation, writer: OutputWriter, bar: Progress):
        self.sim, self.writer, self.bar = sim, writer, bar
        tc, oc = sim.config.time, sim.config.output
        self.dt, self.t_end, self.max_steps = tc.dt, tc.t_end, tc.max_steps
        self.nsteps = None if tc.dt is None else max(1, math.ceil(tc.t_end / tc.dt - 1e-9))
        self.every, self.probe_every = oc.every, oc.probe_every
        self.next_frame = self.next_probe = 0.0
        self.samples: tuple[list, list, list] = ([], [], [])  # times, probe positions, levels
        self.pm = sim.pm
        self.step_hook = hook_has_impls(self.pm, "hydrosph_step_end")

    def run(self) -> float:
        """Run to the end; returns the wall time [s]. Raises RunError on a failed run."""
        sim = self.sim
        if self.pm is not None:
            self.pm.hook.hydrosph_run_start(simulation=sim)
        status = "failed"
        self.wall0 = _time.perf_counter()
        try:
            while True:
                t = sim.t
                eps = 0.5 * (self.dt if self.dt else sim.stable_dt())
                if t >= self.next_frame - eps:
                    self._frame(t)
                if self.probe_every is None or t >= self.next_probe - eps:
                    self._sample(t)
                if self._done(t):
                    break
                self._advance(t)
            self.writer.write_probes(*self.samples)
            check_finite(sim)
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
            self._close(status)
        return sim.wall_time

    def _frame(self, t: float) -> None:
        """Write a frame of the state at ``t`` and the probe samples taken so far."""
        sim = self.sim
        if not sim.rates_current:
            sim.evaluate()
        sim.refresh_state()  # pressure from the density being written
        check_finite(sim)
        self.writer.write_frame(t)
        self.writer.write_probes(*self.samples)
        self.samples = ([], [], [])
        self.writer.sync()
        if self.pm is not None:
            self.pm.hook.hydrosph_output_written(simulation=sim, path=self.writer.tmp, time=t)
        self.next_frame = (round(t / self.every) + 1) * self.every

    def _sample(self, t: float) -> None:
        diag = self.sim.diagnostics
        self.samples[0].append(t)
        self.samples[1].append(diag.probe_positions())
        self.samples[2].append(diag.gauge_levels())
        if self.probe_every is not None:
            self.next_probe = (round(t / self.probe_every) + 1) * self.probe_every

    def _done(self, t: float) -> bool:
        sim = self.sim
        done = (self.nsteps is not None and sim.step_count >= self.nsteps) or \
            t >= self.t_end * (1 - 1e-12)
        return done or (self.max_steps is not None and sim.step_count >= self.max_steps)

    def _advance(self, t: float) -> None:
        """One step (fixed or CFL), the blow-up check, the step hook, the progress display."""
        sim = self.sim
        if self.dt is not None:
            sim.step(self.dt)
            sim.t = sim.step_count * self.dt
        else:
            dt = min(sim.stable_dt(), self.t_end - t)
            sim.step(dt)
            sim.t = t + dt
        check_speed(sim)
        if self.step_hook:
            self.pm.hook.hydrosph_step_end(simulation=sim, step=sim.step_count, time=sim.t)
        wall = _time.perf_counter() - self.wall0
        self.bar.update(sim.t, sim.step_count / max(wall, 1e-9), wall=wall)

    def _close(self, status: str) -> None:
        sim = self.sim
        wall = _time.perf_counter() - self.wall0
        self.bar.update(sim.t, sim.step_count / max(wall, 1e-9), force=True, wall=wall)
        self.bar.close()
        self.writer.close(status, wall_time_s=wall, steps=sim.step_count, t_final=sim.t,
                          neighbour_builds=sim.nl.builds)
        sim.wall_time = wall
        if self.pm is not None:
            self.pm.hook.hydrosph_run_end(simulation=sim, path=self.writer.final, status=status)
