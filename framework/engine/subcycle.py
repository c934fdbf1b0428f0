"""The solids' sub-step of a multi-rate integrator (``Integrator.subcycles_solids``).

:class:`SolidSubstep` holds the plan of the sub-step - every term of the run's plan cut to the
rows of the solid bodies and to the pairs between solid particles (:func:`hydrosph.engine.passes.
restrict`, from the terms' declared selections) - compiled as drivers over the solid rows only,
and evaluates it: :meth:`SolidSubstep.evaluate` recomputes the solids' own rates (their stress
divergence, artificial viscosity and stress, velocity gradient, Jaumann rate, gravity) without
touching any other row, so a sub-step costs the solids' share of the particles.
"""

from __future__ import annotations

import time as _time

import numpy as np

from ..fields import SOLID
from ..kinds import sub_cycled
from .listening import planned
from .passes import compile_subset, restrict


class SolidSubstep:
    """The sub-step plan of one simulation. ``plan``: the restricted plan (for ``hydrosph
    plan``); ``passes``: compiled (empty when the simulation is not compiled); ``written``:
    every field its terms write or add to; ``rows`` / ``fixed``: the solid rows and the
    clamped ones among them (refreshed when the store is reordered)."""

    def __init__(self, sim, announce: bool = False):
        sel = sim.selection
        solid = np.array([ph == "solid" for ph in sel.phase_names], dtype=np.uint8)
        names = ", ".join(b for b, s in zip(sim.body_names, solid) if s)
        self.plan, self._sels = restrict(sim.plan, sel, solid, f"the solid bodies ({names})")
        self.written = sorted({n for t in self.plan.terms for n in (
            *t.cls.writes, *t.cls.overrides, *t.cls.accumulates)})
        self.rows = self.fixed = None
        self.passes = []
        if announce:  # the compile report counts these passes from its start (issue 20)
            planned(len(self.plan.passes))

    def compile(self, sim, ctx) -> None:
        """Compile the sub-step's passes for the simulation's store (``planned`` told the
        listener of them with the main plan's, so the compile report counts them all)."""
        self.refresh(sim.store.arrays)
        self.passes = compile_subset(self.plan, self._sels, sim.kernel, ctx, sim.store.f,
                                     sim.nl, sim.h, sim.r2max, self.rows)

    @staticmethod
    def wanted(sim) -> bool:
        """Whether the simulation needs a sub-step plan (:func:`hydrosph.kinds.sub_cycled`)."""
        return sub_cycled(getattr(sim.integrator, "subcycles_solids", False),
                          sim.selection.phase_names)

    def refresh(self, A) -> None:
        """The solid rows (and clamped solid rows) of the current row order."""
        self.rows = np.flatnonzero(A["phase"] == SOLID)
        fixed = self.rows[np.flatnonzero(A["fixed"][self.rows])]
        self.fixed = fixed if fixed.size else None
        for cp in self.passes:
            cp.rows = self.rows

    def evaluate(self, sim) -> None:
        """The solids' own rates: the accumulators of the solid rows zeroed, the sub-step's
        passes run on those rows, the clamped rows' accelerations zeroed. Every other row is
        left as it is."""
        A, S = sim.store.arrays, self.rows
        for name in sim.accumulators:
            A[name][S] = 0.0
        t0 = _time.perf_counter()
        x = A["x"]
        if sim.nl.needs_rebuild(x):
            sim.nl.build(x)
            sim.timings["neighbours"] += _time.perf_counter() - t0
            t0 = _time.perf_counter()
        for cp in self.passes:
            cp(sim.store.f, sim.nl, sim.h, sim.r2max)
        sim.zero_clamped(self.fixed)
        sim.timings["solid substeps"] += _time.perf_counter() - t0
