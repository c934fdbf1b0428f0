"""A run, top to bottom: :func:`run` checks what the output path holds, takes the run's lock,
sets up a :class:`~hydrosph.runs.simulation.Simulation` (restored from its checkpoint when the run
resumes), opens the output, and hands both to the :class:`TimeLoop`, which steps, writes frames,
probe samples and checkpoints, reports progress, calls the observer hooks and stops cleanly on
SIGTERM, SIGHUP or SIGINT; then the results are returned as an ``xarray.Dataset``. This is the
only module with a time loop.
"""

from __future__ import annotations

import sys
import tempfile
import time as _time
from pathlib import Path

from . import checkpoint as ckpt
from .diagnostics import check_finite, check_speed
from ..errors import InputError, RunError, RunInterrupted
from .output import OutputWriter, frame_bytes
from .particles import Body
from ..pluginmanager import plugin_name
from .preflight import human, preflight
from .progress import CompileReport, Progress, say
from ..engine.listening import listening
from .runfiles import RunFiles, RunLock, check_space, check_start, copy_frames, write_error
from ..engine.schedule import Schedule
from .simulation import Simulation
from .stopping import StopRequest, check_early

#: probe samples are flushed to the file at least this often [s of wall time], so that a
#: kill -9 loses no more than this much of them
PROBE_FLUSH_S = 10.0


def run(config, out: str | Path | None = None, bodies: list[Body] | None = None,
        overwrite: bool = False, progress: bool | str | None = None, registry=None,
        plugin_manager=None, resume: bool = False, *, unsafe_dt: bool = False,
        unsafe_dx: bool = False, memory_budget: int | str | None = None):
    """Run a simulation and return its output as an ``xarray.Dataset``.

    Parameters
    ----------
    config : RunConfig from :func:`hydrosph.load_config` (or a path / dict, loaded for you).
    out : netCDF file to write as the run goes; ``None`` = a temporary file, loaded into memory.
    bodies : user-built bodies (replace the config's case); see :class:`hydrosph.Body`.
    overwrite : replace an existing ``out`` or the ``out.partial`` of a stopped run.
    progress : True = a progress bar, ``"lines"`` = a plain progress line on stderr every 30 s
        of wall time (for logs), False = none; default: the bar when stderr is a terminal.
    registry, plugin_manager : from :func:`hydrosph.pluginmanager.make_plugin_manager` /
        ``build_registry`` (default: built-ins + installed entry points); observer hooks of the
        plugin manager's plugins are called.
    resume : continue the run in ``out.partial`` (or extend a completed ``out`` to a later
        ``time.t_end``) from its last checkpoint; the result is bit-identical to a run that
        was never interrupted.
    unsafe_dt, unsafe_dx, memory_budget : passed to :func:`hydrosph.runs.preflight.preflight`, which
        checks everything before any particle is built: a fixed dt above the stability limit
        and a body under 3 particles across are refused unless allowed here; the memory budget
        (bytes, or e.g. ``"8G"``) defaults to the memory available.

    Raises :class:`~hydrosph.errors.RunInterrupted` when a signal stopped the run (the frame
    and checkpoint of that moment are written; continue with ``resume=True``).
    """
    if registry is None:
        from ..pluginmanager import default_registry

        plugin_manager, registry = default_registry()
    if not hasattr(config, "enabled_terms"):
        from ..config import load_config

        config = load_config(config, registry=registry)
    _check_flags(overwrite=overwrite, resume=resume, unsafe_dt=unsafe_dt, unsafe_dx=unsafe_dx)
    if progress not in (None, True, False, "lines"):
        raise InputError(f"progress: expected True, False, 'lines' or None, got {progress!r}")
    if resume and out is None:
        raise InputError("resume=True needs the output path of the run to continue (out=)")
    est = preflight(config, registry, bodies, out, overwrite=overwrite or resume,
                    unsafe_dt=unsafe_dt, unsafe_dx=unsafe_dx, memory_budget=memory_budget)
    check_early()
    if _shows(progress):
        say(_headline(est, config))
    if out is None:
        with tempfile.TemporaryDirectory(prefix="hydrosph-") as tmp:
            path = Path(tmp) / "run.nc"
            wall = _run(config, RunFiles(path), None, bodies, progress, registry, plugin_manager,
                        checkpoints=False)
            return _result(path, wall, load=True)
    files = RunFiles(Path(out))
    _warn_if_locked()
    with RunLock(files):
        files.remove_debris()
        source = check_start(files, overwrite, resume)
        done = _already_done(files, source, config)
        if done is not None:  # --resume of a completed run to its own t_end: left as it is
            say(done)
            return _result(files.out, 0.0)
        wall = _run(config, files, source, bodies, progress, registry, plugin_manager)
    return _result(files.out, wall)


def _already_done(files: RunFiles, source: Path | None, config) -> str | None:
    """A note when ``source`` is the completed ``OUT`` and the config is the one it ran with
    (the same t_end: nothing to continue; the file is not rewritten), else None."""
    if source != files.out:
        return None
    import yaml

    from .output import output_identity

    ident = output_identity(source)
    if isinstance(ident, str) or ident["status"] != "completed":
        return None
    stored = yaml.safe_load(ident["config"])
    ran = stored["time"]["t_end"]
    changed = [d for d in ckpt.config_differences(stored, config.model_dump(mode="json"))
               if d != "threads"]
    if changed:  # a later t_end extends it; anything else is refused by the resume's checks
        return None
    return (f"--resume: {source} is complete to t = {ran:g} s (its time.t_end): nothing to "
            f"continue, the file is left as it is; give a later time.t_end to extend it")


def _shows(progress) -> bool:
    """Whether the run shows its progress (and so its notices): a bar or log lines."""
    return progress in (True, "lines") or (progress is None and sys.stderr.isatty())


def _headline(est, config) -> str:
    """The run in one line, before it is set up: particles, steps, frames, output size."""
    steps = f"{est.steps:,} steps of {est.dt:.3g} s" if est.dt_fixed else \
        f"at least {est.steps:,} adaptive steps (first {est.dt:.3g} s)"
    return (f"{est.n:,} particles in {len(est.bodies)} bodies, {steps} to t = "
            f"{config.time.t_end:g} s, {est.frames} frames (about {human(est.output_bytes)}); "
            f"setting up")


def _warn_if_locked() -> None:
    import hydrosph

    if not hydrosph.READABLE_WHILE_RUNNING:
        print("warning: netCDF4 was imported before hydrosph, so HDF5 locks the output and "
              "other processes cannot read it while this run goes on; import hydrosph first "
              "(or set HDF5_USE_FILE_LOCKING=FALSE before Python starts)", file=sys.stderr)


def _check_flags(**flags) -> None:
    """The keyword switches of :func:`run` are True or False (``overwrite="no"`` is not)."""
    for name, value in flags.items():
        if not isinstance(value, bool):
            raise InputError(f"{name}: expected True or False, got {value!r}")


def _run(config, files: RunFiles, source: Path | None, bodies, progress, registry,
         plugin_manager, checkpoints: bool = True) -> float:
    """Set up (or restore), open the output, run the loop; returns the wall time [s]."""
    saved = ckpt.load(files.checkpoint) if source is not None else None
    if saved is not None:
        ckpt.check_belongs(saved, source)  # the checkpoint is this output's last one
        ckpt.check_config(saved, config)   # before anything is built
    with listening(CompileReport() if _shows(progress) else None):
        sim = Simulation(config, bodies=bodies, registry=registry, plugin_manager=plugin_manager)
    check_early()  # a Ctrl-C numba swallowed while compiling: stop before the output is made
    _warn_if_dt_unstable(sim)
    _note_threading_layer()
    state = None
    if saved is not None:
        ckpt.check_resumable(saved, sim)
        state = ckpt.restore(sim, saved)
    schedule = Schedule(config.time, config.output, step=config.step_dt())
    capacity = schedule.capacity(None if config.time.dt else sim.stable_dt())[:2]
    writer = _open_output(files, sim, source, state, capacity, checkpoints)
    tc = config.time
    bar = Progress(sys.stderr.isatty() if progress is None else progress, tc.t_end)
    loop = TimeLoop(sim, writer, bar, schedule, files.checkpoint if checkpoints else None, state,
                    stop_file=files.stop if checkpoints else None)
    return loop.run()


def _open_output(files: RunFiles, sim, source: Path | None, state: dict | None,
                 capacity: tuple[int, int], checkpoints: bool) -> OutputWriter:
    """A new output; or, resuming, the stopped run's ``OUT.partial`` continued in place (it
    has room for the frames to come), else a longer copy of the earlier output (an
    extension to a later t_end)."""
    from .. import __version__

    if source == files.partial and _room(source) >= tuple(capacity):
        return OutputWriter.reopen(files.out, sim, state["nframe"], state["nprobe"])
    size = frame_bytes(sim, sim.config.output.precision, capacity)
    check_space(files.out.parent, size, f"the output {files.partial}",
                _checkpoint_bytes(sim) if checkpoints else 0)
    label = _dt_label(sim.config)
    if source is None:
        return OutputWriter(files.out, sim, __version__, label, capacity)
    tmp = files.partial.with_name(files.partial.name + ".resume")
    writer = OutputWriter(files.out, sim, __version__, label, capacity, tmp=tmp)
    try:
        copy_frames(source, writer, state["nframe"], state["nprobe"])
        tmp.replace(files.partial)
    except BaseException:
        writer.ds.close()
        tmp.unlink(missing_ok=True)
        raise
    writer.tmp = files.partial
    return writer


def _room(path: Path) -> tuple[int, int]:
    """(frames, probe samples) an output file has room for."""
    import netCDF4

    with netCDF4.Dataset(path) as ds:
        return ds.dimensions["time"].size, ds.dimensions["probe_time"].size


def _checkpoint_bytes(sim) -> int:
    return sum(a.nbytes for a in sim.store.arrays.values()) + 8 * (sim.n * 40 + 1000)


def _dt_label(config) -> str:
    """The time step as the output's ``dt`` attribute states it."""
    tc = config.time
    if tc.dt is None:
        label = f"adaptive (cfl={tc.cfl:g})"
        return label + (f", solids {tc.solid_substeps} sub-steps" if config.subcycles_solids else "")
    if config.subcycles_solids:
        return f"{tc.dt:g} (water and walls), {tc.solid_substeps} solid sub-steps"
    return f"{config.step_dt():g}"


def _note_threading_layer() -> None:
    """Once per process: numba took another layer than the TBB hydrosph installs."""
    import numba

    from ..engine.threads import layer_notice

    try:
        note = layer_notice(numba.threading_layer())
    except ValueError:  # no parallel region has run: nothing to say yet
        return
    if note:
        print(note, file=sys.stderr)


def _warn_if_dt_unstable(sim) -> None:
    tc = sim.config.time
    dt = sim.config.step_dt()
    if dt is not None:
        limit = sim.stable_dt()
        if dt > limit / tc.cfl:
            print(f"warning: the step {dt:g} s exceeds the acoustic limit h/(c+|v|) = "
                  f"{limit / tc.cfl:.3g} s; the run will likely be unstable", file=sys.stderr)


def _result(path: Path, wall: float, load: bool = False):
    from .output import open_run

    ds = open_run(path, load=load)
    ds.attrs["_simulation_wall_time_s"] = wall
    return ds


def hook_has_impls(pm, name: str) -> bool:
    return pm is not None and bool(getattr(pm.hook, name).get_hookimpls())


def call_observers(pm, hook: str, **kwargs) -> None:
    """Call an observer hook's implementations in pluggy's order (last registered first); one
    that raises stops the run with a RunError naming its plugin."""
    if pm is None:
        return
    for impl in reversed(getattr(pm.hook, hook).get_hookimpls()):
        try:
            impl.function(**{k: kwargs[k] for k in impl.argnames})
        except Exception as exc:
            raise RunError(f"observer plugin '{plugin_name(pm, impl.plugin)}' failed in {hook}: "
                           f"{type(exc).__name__}: {exc}") from exc


class TimeLoop:
    """Steps a simulation to ``time.t_end``: frames every ``output.every`` and one at the end,
    probe samples every
    ``output.probe_every`` (or step), checkpoints (``output.checkpoint_every`` of simulated time
    or ``output.checkpoint_wall`` of wall time, and at every clean stop), observer hooks,
    progress; closes the output. ``state``: the loop position of a restored checkpoint."""

    def __init__(self, sim: Simulation, writer: OutputWriter, bar: Progress, schedule: Schedule,
                 checkpoint: Path | None = None, state: dict | None = None,
                 stop_file: Path | None = None):
        self.sim, self.writer, self.bar, self.schedule = sim, writer, bar, schedule
        oc = sim.config.output
        self.checkpoint, self.ckpt_every, self.ckpt_wall = checkpoint, oc.checkpoint_every, \
            oc.checkpoint_wall
        state = state or {}
        self.next_frame = state.get("next_frame", 0.0)
        self.next_probe = state.get("next_probe", 0.0)
        self.next_ckpt = state.get("next_ckpt", 0.0)
        self.last_sampled = state.get("last_sampled", -1)
        self.wall_before = state.get("wall", 0.0)  # the wall time of the run before a resume
        self.samples: tuple[list, list, list] = ([], [], [])  # times, probe positions, levels
        self.pm = sim.pm
        self.step_hook = hook_has_impls(self.pm, "hydrosph_step_end")
        self.stop = StopRequest(stop_file)
        self.framed = False  # a frame was written at the current time

    def position(self) -> dict:
        """Where the loop stands, as a checkpoint records it."""
        return {"next_frame": self.next_frame, "next_probe": self.next_probe,
                "next_ckpt": self.next_ckpt, "last_sampled": self.last_sampled,
                "nframe": self.writer.nframe, "nprobe": self.writer.nprobe,
                "run_id": self.writer.run_id,
                "wall": self.wall_before + _time.perf_counter() - self.wall0}

    def run(self) -> float:
        """Run to the end; returns the wall time [s]. Raises RunError on a failed run and
        RunInterrupted when a signal stopped it."""
        sim = self.sim
        status = "failed"
        self.wall0 = self.last_flush = self.last_ckpt_wall = _time.perf_counter()
        self.step0 = sim.step_count  # a resumed run reports its own speed
        with self.stop.installed():
            try:
                call_observers(self.pm, "hydrosph_run_start", simulation=sim)
                status = self._loop()
            except (RunError, InputError):
                raise
            except Exception as exc:
                raise RunError(f"at t = {sim.t:.6g} s (step {sim.step_count}): "
                               f"{type(exc).__name__}: {exc}") from exc
            finally:
                self._close(status)
        if status == "interrupted":
            raise RunInterrupted(self.stop.signum, self.writer.final, sim.t,
                                 by=self.stop.file if self.stop.by_file else None)
        return sim.wall_time

    def _loop(self) -> str:
        sim = self.sim
        while True:
            t = sim.t
            eps = 0.5 * (self.schedule.dt if self.schedule.dt else sim.stable_dt())
            self.framed = False
            if self.schedule.due(t, self.next_frame, eps):
                self._frame(t)
            if self._sample_due(t, eps):
                self._sample(t)
            if self._checkpoint_due(t, eps):
                self._checkpoint()
            if self.schedule.done(t, sim.step_count):
                break
            if self.stop.asked():
                self._interrupt(t)
                return "interrupted"
            self._advance(t)
        self._flush()
        check_finite(sim)
        self._checkpoint()  # at every clean stop
        if not self.framed:  # t_end between two frame times: the end state is a frame too
            self._frame(t)  # (after the checkpoint: an extension to a later t_end resumes
        return "completed"      # from it without this off-schedule frame, as a longer run would)

    def _sample_due(self, t: float, eps: float) -> bool:
        if self.schedule.probe_every is None:
            return self.sim.step_count != self.last_sampled
        return self.schedule.due(t, self.next_probe, eps)

    def _checkpoint_due(self, t: float, eps: float) -> bool:
        if self.checkpoint is None:
            return False
        wall = self.ckpt_wall is not None and \
            _time.perf_counter() - self.last_ckpt_wall >= self.ckpt_wall
        if self.ckpt_every is None:
            return self.framed or wall
        return self.schedule.due(t, self.next_ckpt, eps) or wall

    def _frame(self, t: float) -> None:
        """Write a frame of the state at ``t`` and the probe samples taken so far."""
        sim = self.sim
        if not sim.rates_current:
            sim.evaluate()
        sim.refresh_state()  # pressure from the density being written
        check_finite(sim)
        self._io(self.writer.write_frame, t)
        self._flush()
        call_observers(self.pm, "hydrosph_output_written", simulation=sim, path=self.writer.tmp,
                       time=t)
        self.next_frame = self.schedule.following(t, self.schedule.every)
        self.framed = True

    def _sample(self, t: float) -> None:
        diag = self.sim.diagnostics
        self.samples[0].append(t)
        self.samples[1].append(diag.probe_positions())
        self.samples[2].append(diag.gauge_levels())
        self.last_sampled = self.sim.step_count
        if self.schedule.probe_every is not None:
            self.next_probe = self.schedule.following(t, self.schedule.probe_every)

    def _flush(self) -> None:
        """Write the probe samples taken so far, then the counters (``mark``), synced."""
        self._io(self.writer.write_probes, *self.samples)
        self.samples = ([], [], [])
        self._io(self.writer.mark)
        self.last_flush = _time.perf_counter()

    def _checkpoint(self) -> None:
        if self.checkpoint is None:
            return
        self._flush()
        if self.ckpt_every is not None:
            self.next_ckpt = self.schedule.following(self.sim.t, self.ckpt_every)
        try:
            ckpt.save(self.checkpoint, self.sim, self.position())
        except OSError as exc:
            raise write_error(self.checkpoint, exc, self.writer.nframe) from None
        self.last_ckpt_wall = _time.perf_counter()

    def _interrupt(self, t: float) -> None:
        """A signal: checkpoint (the resume starts here and drops the frame below), then a
        frame of this moment, so that the partial output shows where the run stopped."""
        self._checkpoint()
        if not self.framed:
            self._frame(t)

    def _io(self, fn, *args) -> None:
        try:
            fn(*args)
        except (OSError, RuntimeError) as exc:
            raise write_error(self.writer.tmp, exc, self.writer.nframe) from None

    def _advance(self, t: float) -> None:
        """One step (fixed or CFL), the blow-up check, the step hook, the progress display."""
        sim = self.sim
        if self.schedule.dt is not None:
            sim.step(self.schedule.dt)
            sim.t = sim.step_count * self.schedule.dt
        else:
            dt = min(sim.stable_dt(), self.schedule.t_end - t)
            sim.step(dt)
            sim.t = t + dt
        check_speed(sim)
        if self.step_hook:
            call_observers(self.pm, "hydrosph_step_end", simulation=sim, step=sim.step_count,
                           time=sim.t)
        now = _time.perf_counter()
        if any(self.samples) and now - self.last_flush >= PROBE_FLUSH_S:
            self._flush()
        wall = now - self.wall0
        self.bar.update(sim.t, (sim.step_count - self.step0) / max(wall, 1e-9), wall=wall)

    def _close(self, status: str) -> None:
        """Flush the pending probe samples (a failed run keeps them too) and close the file."""
        sim = self.sim
        wall = _time.perf_counter() - self.wall0
        self.bar.update(sim.t, (sim.step_count - self.step0) / max(wall, 1e-9), force=True,
                        wall=wall)
        self.bar.close()
        sim.wall_time = self.wall_before + wall  # every segment of a resumed run
        try:
            self.writer.write_probes(*self.samples)
        except (OSError, RuntimeError):
            pass  # the probe samples up to the last flush are kept
        self.samples = ([], [], [])
        try:
            self.writer.close(status, wall_time_s=sim.wall_time, steps=sim.step_count,
                              t_final=sim.t, neighbour_builds=sim.nl.builds)
        except (OSError, RuntimeError) as exc:
            raise write_error(self.writer.tmp, exc, self.writer.nframe) from None
        call_observers(self.pm, "hydrosph_run_end", simulation=sim, path=self.writer.final,
                       status=status)
