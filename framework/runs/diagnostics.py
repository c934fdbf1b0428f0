"""What a run measures besides its frames: probe positions, water-level gauges, momentum."""

from __future__ import annotations

import numpy as np

from ..errors import InputError, RunError
from ..fields import FLUID
from .particles import ProbeRef


class Diagnostics:
    """Probes (tracked particles) and gauges (water levels) of one run.

    Parameters
    ----------
    particles : the :class:`hydrosph.runs.bodies.Particles` of the run (store and bodies).
    dx : the particle spacing [m] (the gauges' column tolerance).
    """

    def __init__(self, particles, dx: float):
        self.store = particles.store
        self.dx = dx
        geo = particles.geometry
        self.gauge_names = list(geo.gauges)
        self.gauge_x = np.array([geo.gauges[k] for k in self.gauge_names], dtype=float)
        self.probe_names = list(geo.probes)
        self.probe_pids = np.array([_probe_pid(particles, r) for r in geo.probes.values()],
                                   dtype=np.int64)

    def probe_positions(self) -> np.ndarray:
        rows = self.store.index_of[self.probe_pids]
        return self.store.arrays["x"][rows].copy()

    def gauge_levels(self) -> np.ndarray:
        """Water level [m] at each gauge: the top of the connected fluid column.

        Fluid particles with |x - x_g| <= dx are sorted by height; starting from the lowest, the
        column continues while consecutive particles are less than 2 dx apart (splashes and
        droplets above a gap do not count). Level = top particle's y + dx/2 (the particle's
        half spacing). NaN where no fluid is at the gauge.
        """
        out = np.full(len(self.gauge_names), np.nan)
        if not len(out):
            return out
        A = self.store.arrays
        xs = A["x"][A["phase"] == FLUID]
        for k, xg in enumerate(self.gauge_x):
            y = np.sort(xs[np.abs(xs[:, 0] - xg) <= self.dx, 1])
            if y.size == 0:
                continue
            gaps = np.flatnonzero(np.diff(y) > 2.0 * self.dx)
            top = y[gaps[0]] if gaps.size else y[-1]
            out[k] = top + 0.5 * self.dx
        return out

    def total_momentum(self) -> np.ndarray:
        """Sum of m v over all particles [kg m s-1 per m of depth]."""
        A = self.store.arrays
        return (A["m"][:, None] * A["v"]).sum(axis=0)


def _probe_pid(particles, ref: ProbeRef) -> int:
    names = [b.name for b in particles.bodies]
    if ref.body not in particles.body_offset:
        raise InputError(f"probe on unknown body '{ref.body}'; bodies: {', '.join(names)}")
    body = particles.bodies[names.index(ref.body)]
    if not 0 <= ref.index < body.n:
        raise InputError(f"probe index {ref.index} outside body '{ref.body}' (n={body.n})")
    return particles.body_offset[ref.body] + ref.index


def check_finite(sim) -> None:
    """Stop with a :class:`~hydrosph.errors.RunError` when the state is not finite."""
    A = sim.store.arrays
    for name in ("x", "v", "rho"):
        if not np.all(np.isfinite(A[name])):
            raise RunError(
                f"the simulation became unstable at t = {sim.t:.6g} s (step "
                f"{sim.step_count}): non-finite {name}. Reduce time.dt (CFL limit here "
                f"~{sim.stable_dt():.3g} s) or check the material parameters")
    if np.any(A["rho"] <= 0):
        raise RunError(f"non-positive density at t = {sim.t:.6g} s (step {sim.step_count}); "
                       f"reduce time.dt")


def check_speed(sim) -> None:
    """Stop with a clear error when a particle moves faster than the largest sound speed.

    Weakly-compressible SPH needs |v| << c0; a particle faster than max c0 is a numerical
    blow-up (it would also force a neighbour-list rebuild at every step and crawl on)."""
    A = sim.store.arrays
    v2 = np.einsum("ij,ij->i", A["v"], A["v"])
    k = int(np.argmax(v2))
    cmax = sim.particles.sound_speed_max
    if v2[k] > cmax * cmax:
        x, y = A["x"][k]
        raise RunError(
            f"the simulation became unstable at t = {sim.t:.6g} s (step {sim.step_count}): "
            f"particle {int(sim.store.pid[k])} of body '{sim.body_names[int(A['group'][k])]}'"
            f" at ({x:.4g}, {y:.4g}) m moves at {np.sqrt(v2[k]):.3g} m/s, faster than the "
            f"largest sound speed c0 = {cmax:.3g} m/s. Reduce time.dt or dx, or check the "
            f"interaction terms near that point (the output so far is kept, status failed)")
