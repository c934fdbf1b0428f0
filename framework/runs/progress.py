"""Progress display of a run: a rich bar on a terminal, plain lines in logs, or nothing."""

from __future__ import annotations

import sys
import time as _time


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
            print(f"hydrosph: t = {t:.4g} / {self.t_end:.4g} s ({100 * frac:.1f} %), "
                  f"{sps:.0f} steps/s, wall {wall / 60:.1f} min, ETA {eta / 60:.1f} min",
                  file=sys.stderr, flush=True)
            self.last = now

    def close(self) -> None:
        if self.mode == "bar":
            self.bar.stop()
