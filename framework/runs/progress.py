"""Progress display of a run: a rich bar on a terminal, plain lines in logs, or nothing; the
one-line notices of what a command is doing before the bar can start (:func:`say`), and what
numba is compiling (:class:`CompileReport`)."""

from __future__ import annotations

import sys
import threading
import time as _time


def say(text: str) -> None:
    """A notice on stderr (a terminal or a log alike): ``hydrosph: <text>``."""
    print(f"hydrosph: {text}", file=sys.stderr, flush=True)


class CompileReport:
    """What the passes' compilation shows (a listener of :mod:`hydrosph.engine.listening`).

    Nothing while the passes load from the cache at once. Once a pass has taken
    ``QUIET_S`` seconds (numba is compiling it), a line says how many passes there are. Then
    one line per pass follows as each finishes, with a count, and a last line gives the
    total time."""

    QUIET_S = 1.0

    def __init__(self, tell=say):
        self.tell = tell
        self.total = self.done = 0
        self.loud = False
        self.t0 = self.t_pass = None
        self.timer: threading.Timer | None = None
        self.lock = threading.Lock()

    def planned(self, n: int) -> None:
        self.total += n

    def started(self, name: str) -> None:
        self.t_pass = _time.perf_counter()
        if self.t0 is None:
            self.t0 = self.t_pass
        if not self.loud:
            self.timer = threading.Timer(self.QUIET_S, self._announce, (name,))
            self.timer.daemon = True
            self.timer.start()

    def _announce(self, name: str) -> None:
        with self.lock:
            if self.loud:
                return
            self.loud = True
            self.tell(f"compiling {self.total} passes with numba (the first run of this plan "
                      f"on this machine; they are cached for the next runs): {self.done} done, "
                      f"now {name}")

    def finished(self, name: str) -> None:
        if self.timer is not None:
            self.timer.cancel()
        with self.lock:
            self.done += 1
            if self.loud:
                self.tell(f"compiled {self.done}/{self.total}: {name} "
                          f"({_time.perf_counter() - self.t_pass:.1f} s)")

    def close(self) -> None:
        if self.timer is not None:
            self.timer.cancel()
        with self.lock:
            if self.loud and self.t0 is not None:
                self.tell(f"{self.done} passes ready in {_time.perf_counter() - self.t0:.0f} s")


class Progress:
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
            say(f"t = {t:.4g} / {self.t_end:.4g} s ({100 * frac:.1f} %), {sps:.0f} steps/s, "
                f"wall {wall / 60:.1f} min, ETA {eta / 60:.1f} min")
            self.last = now

    def close(self) -> None:
        if self.mode == "bar":
            self.bar.stop()
