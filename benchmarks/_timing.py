"""What the benchmarks share: timed steps of a simulation."""

from __future__ import annotations

import time


def timed_steps(sim, dt: float, steps: int) -> float:
    """Zero the simulation's stage timings, take ``steps`` steps of ``dt``; the wall time [s]
    (``sim.timings`` then holds the seconds per stage of these steps)."""
    for k in sim.timings:
        sim.timings[k] = 0.0
    t0 = time.perf_counter()
    for _ in range(steps):
        sim.step(dt)
    return time.perf_counter() - t0
