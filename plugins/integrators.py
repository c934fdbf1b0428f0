"""Time integrators. Each advances every (state <- rate) pair of the field catalogue
(x <- v, v <- a, rho <- drho, tau <- dtau, and any pair a plugin declares).

leapfrog (default): kick-drift-kick with one evaluation of the rates per step::

    y_half = y_n + dt/2 * r_n           for y in (v, rho, tau, ...)
    x_{n+1} = x_n + dt * v_half
    r_{n+1} = rates(x_{n+1}, y_half + dt/2 * r_n)      (predicted state)
    y_{n+1} = y_half + dt/2 * r_{n+1}

Second order in x and v, time-reversible for velocity-independent forces.

symplectic_euler: v += dt a (and rho, tau alike), then x += dt v. First order, one evaluation.

Particles move with ``sim.drift_velocity()``: v, plus ``v_extra`` when a term (e.g. ``xsph``)
produces it. Clamped particles (``fixed``) have a = 0, v = 0 and v_extra = 0: they never move.
"""

from __future__ import annotations

from hydrosph.kinds import Integrator
from hydrosph.pluginmanager import hookimpl


class Leapfrog(Integrator):
    """Kick-drift-kick leapfrog, one rate evaluation per step."""

    type = "leapfrog"
    evaluations_per_step = 1

    def step(self, sim, dt: float) -> None:
        if not sim.rates_current:
            sim.evaluate()
        f = sim.f
        half = {}
        for s, r in sim.integrated:
            y = getattr(f, s)
            y += 0.5 * dt * getattr(f, r)
            half[s] = y.copy()
        f.x[...] += dt * sim.drift_velocity()
        for s, r in sim.integrated:
            getattr(f, s)[...] += 0.5 * dt * getattr(f, r)
        sim.evaluate()
        for s, r in sim.integrated:
            y = getattr(f, s)
            y[...] = half[s]
            y += 0.5 * dt * getattr(f, r)


class SymplecticEuler(Integrator):
    """Semi-implicit Euler, one rate evaluation per step."""

    type = "symplectic_euler"
    evaluations_per_step = 1

    def step(self, sim, dt: float) -> None:
        sim.evaluate()
        f = sim.f
        for s, r in sim.integrated:
            getattr(f, s)[...] += dt * getattr(f, r)
        f.x[...] += dt * sim.drift_velocity()
        sim.rates_current = False


@hookimpl
def hydrosph_register_integrators(registry):
    registry.add_integrator(Leapfrog)
    registry.add_integrator(SymplecticEuler)
