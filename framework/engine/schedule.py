"""When a run writes frames and probe samples, and how many it will write.

The time loop (:class:`hydrosph.runs.runner.TimeLoop`) asks :class:`Schedule` whether a frame or a
probe sample is due and when the next one is (and writes one more frame at the end when
``time.t_end`` falls between two frame times, so the end state is always a frame); the output (:class:`hydrosph.runs.output.OutputWriter`)
asks it how many there will be, so the file can be allocated in full before the first step: a
run never grows its output file, so a full disk or a file-size limit is found before it starts,
never halfway through a frame. With a fixed time step the counts are exact (the same rules
applied to the step times); with an adaptive step they are upper bounds and the file is
compacted when the run completes.
"""

from __future__ import annotations

import math

import numpy as np

#: runs with more steps than this get estimated counts (the exact ones need the step times)
EXACT_LIMIT = 20_000_000


class Schedule:
    """The timing rules of one run (``time`` and ``output`` sections of its config)."""

    def __init__(self, time_cfg, output_cfg, step: float | None | str = "time.dt"):
        """``step``: the loop's fixed step (``RunConfig.step_dt()``; default ``time.dt``)."""
        self.dt = time_cfg.dt if step == "time.dt" else step
        self.t_end, self.max_steps = time_cfg.t_end, time_cfg.max_steps
        self.every, self.probe_every = output_cfg.every, output_cfg.probe_every
        self.nsteps = None if self.dt is None else max(1, math.ceil(self.t_end / self.dt - 1e-9))

    @staticmethod
    def due(t: float, next_t: float, eps: float) -> bool:
        """A frame (or sample) planned at ``next_t`` is written at the first step time within
        half a step of it."""
        return t >= next_t - eps

    @staticmethod
    def following(t: float, every: float) -> float:
        """The planned time of the next frame after one written at ``t``."""
        return (round(t / every) + 1) * every

    def done(self, t: float, steps: int) -> bool:
        done = (self.nsteps is not None and steps >= self.nsteps) or t >= self.t_end * (1 - 1e-12)
        return done or (self.max_steps is not None and steps >= self.max_steps)

    def step_times(self) -> np.ndarray | None:
        """Every time the loop will stand at (fixed dt), as the loop computes it: n * dt."""
        if self.dt is None:
            return None
        n = self.nsteps if self.max_steps is None else min(self.nsteps, self.max_steps)
        if n > EXACT_LIMIT:
            return None
        return np.arange(n + 1, dtype=np.int64).astype(np.float64) * self.dt

    def capacity(self, dt_estimate: float | None = None) -> tuple[int, int, bool]:
        """(frames, probe samples, exact) the output needs room for. ``dt_estimate``: the
        expected adaptive step, for the probe samples of ``probe_every: null``."""
        times = self.step_times()
        if times is not None:
            eps = 0.5 * self.dt
            frames, last = _count(times, self.every, eps)
            frames += last != len(times) - 1  # the end state between two frame times: a frame
            probes = len(times) if self.probe_every is None else \
                _count(times, self.probe_every, eps)[0]
            return frames, probes, True
        frames = math.ceil(self.t_end / self.every) + 2
        if self.probe_every is not None:
            probes = math.ceil(self.t_end / self.probe_every) + 2
        else:
            step = dt_estimate or self.t_end / 1000.0
            probes = min(math.ceil(2.0 * self.t_end / step) + 16, 1_000_000)
        if self.max_steps is not None:
            frames, probes = min(frames, self.max_steps + 1), min(probes, self.max_steps + 1)
        return frames, probes, False


def _count(times: np.ndarray, every: float, eps: float) -> tuple[int, int]:
    """How many of the step ``times`` the frame rule selects (one frame per planned time), and
    the index of the last one selected."""
    count, nxt, i, last = 0, 0.0, -1, -1
    while True:  # at most one per step time (an interval shorter than dt samples every step)
        i = max(int(np.searchsorted(times, nxt - eps, side="left")), i + 1)
        if i >= len(times):
            return count, last
        t = float(times[i])
        count, last = count + 1, i
        nxt = Schedule.following(t, every)
