"""Config -> plugins -> bodies -> plan -> compiled passes -> time loop -> output."""

from __future__ import annotations

import math
import time as _time
from pathlib import Path

import numpy as np

from . import jit
from .codegen import compile_pass
from .errors import ConfigError, InputError, PluginError, RunError
from .particles import Body, CaseGeometry, ParticleStore, ProbeRef
from .scheduler import build_plan
from .terms import AFTER_STEP, PlanContext

#: material phases, in the order of the ``phase`` field's codes
PHASES = ("fluid", "solid", "wall")


class Simulation:
    """One run: particles, plan and integrator, ready to step.

    Parameters
    ----------
    config : a validated RunConfig (see :func:`hydrosph.load_config`).
    bodies : optional list of :class:`hydrosph.Body`; replaces the config's ``case``.
    registry : plugin registry; default: built-ins + installed entry points.
    compile : compile the passes (False: check everything, build particles and plan only).
    """

    def __init__(self, config, bodies: list[Body] | None = None, registry=None, plugin_manager=None,
                 compile: bool = True):
        if registry is None:
            from .pluginmanager import default_registry

            plugin_manager, registry = default_registry()
        self.pm = plugin_manager
        self.registry = registry
        self.config = config
        self.dx = float(config.dx)
        self.h = config.kernel.h_factor * self.dx
        self.kernel = registry.kernels[config.kernel.type].obj
        self.threads = jit.set_threads(config.threads)

        self.geometry = self._geometry(bodies)
        self.bodies = self.geometry.bodies
        self.body_names = [b.name for b in self.bodies]
        self.material_names = [b.material for b in self.bodies]
        self.phase_names = [getattr(self._material(m), "phase", "solid")
                            for m in self.material_names]
        for m, ph in zip(self.material_names, self.phase_names):
            if ph not in PHASES:
                raise PluginError(f"material '{m}': phase {ph!r} is not one of {', '.join(PHASES)}")
        self._fill_particles()
        # material constants, fixed for the run: the largest c0 (blow-up check, every step) and
        # the fastest signal speed (CFL limit): c0, or in a solid with shear modulus G the
        # P-wave speed sqrt(c0^2 + 4G / (3 rho0))
        A = self.store.arrays
        self.c0_max = float(A["c0"].max())
        c2 = A["c0"] ** 2
        if "G" in A:
            c2 = c2 + 4.0 * A["G"] / (3.0 * A["rho0"])
        self.signal_speed_max = float(np.sqrt(c2.max()))

        self.plan = build_plan(config.enabled_terms(), registry)
        ctx = PlanContext(self.dx, self.h, self.kernel, dict(config.materials), self.body_names,
                          terms=config.enabled_terms())
        self.passes = []      # the evaluation of the rates, in order
        self.after_step = []  # constraint passes, run on the new state after each step
        for p in self.plan.passes:
            sel = [self._mask(t, p.kind) for t in p.terms]
            masks = [m for m, _ in sel]
            rows = [r for _, r in sel]
            consts = [t.cls.constants(t.params, ctx) for t in p.terms]
            if not compile:
                continue
            compiled = compile_pass(p, self.plan, self.kernel, [m is not None for m in masks],
                                    [list(c) for c in consts], [r is not None for r in rows])
            flat = np.array([float(v) for c in consts for v in c.values()] or [0.0])
            dummy = np.ones((1, 1) if p.kind == "pair" else (1,), dtype=np.uint8)
            args = (tuple(m if m is not None else dummy for m in masks),)
            if p.kind == "pair":
                args += (tuple(r if r is not None else dummy[0] for r in rows),)
            (self.after_step if p.stage in AFTER_STEP else self.passes).append(
                (compiled, flat, args))

        produced = {f for t in self.plan.terms for f in (*t.cls.writes, *t.cls.accumulates)}
        self.accumulators = [n for n, s in registry.fields.specs.items()
                             if s.role == "accumulator" and n in produced]
        self.integrated = [(s.rate_of, n) for n, s in registry.fields.specs.items()
                           if s.role == "accumulator" and s.rate_of and n in produced]
        self.has_extra_drift = "v_extra" in produced
        self.integrator = registry.integrators[config.time.integrator].obj()

        from .neighbours import NeighbourList

        self.nl = NeighbourList(self.kernel.support * self.h, config.neighbours.skin * self.h)
        self.gauge_names = list(self.geometry.gauges)
        self.gauge_x = np.array([self.geometry.gauges[k] for k in self.gauge_names], dtype=float)
        self.probe_names = list(self.geometry.probes)
        self.probe_pids = np.array([self._probe_pid(r) for r in self.geometry.probes.values()],
                                   dtype=np.int64)
        self.x0_by_id = self.store.by_id("x")
        self.rates_current = False
        self.t = 0.0
        self.step_count = 0
        self.timings: dict[str, float] = {"neighbours": 0.0, "integrate": 0.0}
        for compiled, *_ in (*self.passes, *self.after_step):
            self.timings[f"pass:{compiled.pass_.stage}"] = 0.0
        self.apply_constraints()  # the initial state obeys the bounds too

    # ------------------------------------------------------------------ set-up
    def _geometry(self, bodies) -> CaseGeometry:
        cfg = self.config
        if bodies is not None:
            geo = CaseGeometry(bodies=[b.validated() for b in bodies])
        else:
            if cfg.case is None:
                raise ConfigError("case: required (e.g. `case: {type: rubber_rings}`) unless "
                                  "bodies are given from Python: hydrosph.run(config, bodies=[...])")
            case_cls = self.registry.cases[cfg.case.type].obj
            geo = case_cls.build(cfg.case, self.dx)
            geo.bodies = [b.validated() for b in geo.bodies]
        names = [b.name for b in geo.bodies]
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise InputError(f"body names must be unique; repeated: {', '.join(sorted(dup))}")
        for b in geo.bodies:
            if b.material not in cfg.materials:
                raise ConfigError(
                    f"materials: body '{b.name}' uses material '{b.material}', which is not "
                    f"defined; defined: {', '.join(cfg.materials) or 'none'} - add "
                    f"materials.{b.material}")
        for name, pc in cfg.probes.items():
            if pc.body not in names:
                raise ConfigError(f"probes.{name}.body: unknown body '{pc.body}'; bodies: "
                                  f"{', '.join(names)}")
            body = geo.bodies[names.index(pc.body)]
            k = int(np.argmin(np.sum((body.x - np.asarray(pc.near)) ** 2, axis=1)))
            geo.probes[name] = ProbeRef(pc.body, k)
        for name, gc in cfg.gauges.items():
            geo.gauges[name] = float(gc.x)
        return geo

    def _fill_particles(self) -> None:
        n = sum(b.n for b in self.bodies)
        self.store = ParticleStore(self.registry.fields, n)
        A = self.store.arrays
        k = 0
        self.body_offset = {}
        gravity = self.config.enabled_terms().get("gravity")  # for the hydrostatic start
        for g, b in enumerate(self.bodies):
            sl = slice(k, k + b.n)
            self.body_offset[b.name] = k
            mat = self.config.materials[b.material]
            props = self.registry.materials[mat.type].obj.properties(mat)
            for name, value in props.items():
                A[name][sl] = value
            A["x"][sl] = b.x
            A["x0"][sl] = b.x
            A["v"][sl] = b.v
            A["v"][sl][b.fixed] = 0.0
            A["rho"][sl] = b.rho if b.rho is not None else props["rho0"]
            surface = self.geometry.hydrostatic.get(b.name)
            if b.rho is None and surface is not None and gravity is not None and gravity.enabled:
                gabs = math.hypot(gravity.gx, gravity.gy)  # hydrostatic start (Eq 8 inverted)
                A["rho"][sl] = props["rho0"] * (
                    1.0 + gabs * (surface - b.x[:, 1]) / props["c0"] ** 2)
            vol = self.dx ** 2 if b.volume is None else b.volume
            A["m"][sl] = A["rho"][sl] * vol
            A["group"][sl] = g
            A["phase"][sl] = PHASES.index(self.phase_names[g])
            A["mat"][sl] = list(self.config.materials).index(b.material)
            A["fixed"][sl] = b.fixed
            k += b.n
        self.n = n
        self.fixed_rows = None
        self._update_fixed_rows()

    def _update_fixed_rows(self) -> None:
        rows = np.flatnonzero(self.store.arrays["fixed"])
        self.fixed_rows = rows if rows.size else None
        rows = np.flatnonzero(self.store.arrays["phase"] == PHASES.index("wall"))
        self.wall_rows = rows if rows.size else None

    def _material(self, name: str):
        """The material class of the material called ``name`` (under ``materials:``)."""
        return self.registry.materials[self.config.materials[name].type].obj

    def _expand(self, name: str, where: str, default: bool = False) -> list[int]:
        """Body indices of a body, material or phase name (a phase may match no body).

        A term's own defaults (``default``) name phases, also when a body or material happens to
        be called "solid" or "fluid"."""
        groups = [] if default and name in PHASES else [
            g for g, (b, m) in enumerate(zip(self.body_names, self.material_names))
            if name in (b, m)]
        if not groups:
            groups = [g for g, ph in enumerate(self.phase_names) if ph == name]
        if not groups and name not in PHASES:
            raise ConfigError(f"{where}: unknown body, material or phase '{name}'; bodies: "
                              f"{', '.join(self.body_names)}; materials: "
                              f"{', '.join(self.config.materials)}; phases: {', '.join(PHASES)}")
        return groups

    def _rows(self, names, where: str, default: bool = False):
        if not names:
            return None
        m = np.zeros(len(self.bodies), dtype=np.uint8)
        for name in names:
            m[self._expand(name, where, default)] = 1
        return None if m.all() else m  # all particles: no mask, no branch in the loop

    def _mask(self, t, kind: str):
        """(pair mask, row mask) of a pair term, (row mask, None) of a particle term; None =
        everything. The term's defaults (phases) apply where the config gives none."""
        key = f"terms.{t.config_key}"
        G = len(self.bodies)
        if kind == "pair":
            if t.name == t.config_key and t.params.on is not None:
                rows = self._rows(t.params.on, f"{key}.on")
            else:
                rows = self._rows(t.cls.default_on, f"{key}.on", default=True)
            between = t.params.between
            default = between is None
            if default:
                between = t.cls.default_between
            if not between:
                return None, rows
            m = np.zeros((G, G), dtype=np.uint8)
            for a, b in between:
                for ga in self._expand(a, f"{key}.between", default):
                    for gb in self._expand(b, f"{key}.between", default):
                        m[ga, gb] = m[gb, ga] = 1
            return (None if m.all() else m), rows
        if t.params.between is not None and t.name == t.config_key:
            raise ConfigError(f"{key}.between: '{t.name}' is a particle term; use `on`")
        if t.params.gradient != "default" and t.name == t.config_key:
            raise ConfigError(f"{key}.gradient: '{t.name}' is a particle term; it has no "
                              f"kernel gradient to choose")
        sel = t.params.on
        if sel is None and t.params.between is not None:  # companion of a pair term
            sel = sorted({n for pair in t.params.between for n in pair})
        if sel is None:
            return self._rows(t.cls.default_on, f"{key}.on", default=True), None
        return self._rows(sel, f"{key}.on"), None

    def _probe_pid(self, ref: ProbeRef) -> int:
        if ref.body not in self.body_offset:
            raise InputError(f"probe on unknown body '{ref.body}'")
        body = self.bodies[self.body_names.index(ref.body)]
        if not 0 <= ref.index < body.n:
            raise InputError(f"probe index {ref.index} outside body '{ref.body}' (n={body.n})")
        return self.body_offset[ref.body] + ref.index

    # ------------------------------------------------------------------ stepping
    @property
    def f(self):
        return self.store.f

    def evaluate(self) -> None:
        """Compute every rate (a, drho, dtau, ...) at the current state."""
        A = self.store.arrays
        for name in self.accumulators:
            A[name].fill(0.0)
        t0 = _time.perf_counter()
        if self.nl.needs_rebuild(A["x"]):
            self.nl.build(A["x"])
        t1 = _time.perf_counter()
        self.timings["neighbours"] += t1 - t0
        for compiled, consts, masks in self.passes:
            t0 = _time.perf_counter()
            self._run_pass(compiled, consts, masks)
            self.timings[f"pass:{compiled.pass_.stage}"] += _time.perf_counter() - t0
        if self.fixed_rows is not None:
            for name in self.accumulators:
                if self.registry.fields[name].rate_of == "v" or name == "v_extra":
                    A[name][self.fixed_rows] = 0.0
        if self.wall_rows is not None:  # rigid walls: no rate at all (rho = rho0, tau = 0)
            for name in self.accumulators:
                A[name][self.wall_rows] = 0.0
        self.rates_current = True

    def _run_pass(self, compiled, consts, masks) -> None:
        if compiled.pass_.kind == "pair":
            r2max = (self.kernel.support * self.h) ** 2
            compiled.func(self.nl.start, self.nl.nbr, self.h, r2max, self.store.f, consts, *masks)
        else:
            compiled.func(self.store.f, consts, *masks)

    def drift_velocity(self):
        """The velocity particles move with: v, plus ``v_extra`` when a term produces it."""
        A = self.store.arrays
        if self.has_extra_drift:
            return A["v"] + A["v_extra"]
        return A["v"]

    def refresh_state(self) -> None:
        """Re-run the ``state`` and ``boundary`` stages (EOS, wall pressure, ...) on the current
        state without touching the rates.

        The integrator evaluates rates on a predicted state; before a frame is written the
        derived per-particle fields are made consistent with the state actually stored.
        """
        x = self.store.arrays["x"]
        for compiled, consts, masks in self.passes:
            if compiled.pass_.stage in ("state", "boundary"):
                if compiled.pass_.kind == "pair" and self.nl.needs_rebuild(x):
                    self.nl.build(x)
                self._run_pass(compiled, consts, masks)

    def prepare_step(self) -> None:
        """At a step boundary: rebuild (and sort) the neighbour list when particles moved."""
        x = self.store.arrays["x"]
        if self.nl.needs_rebuild(x):
            t0 = _time.perf_counter()
            if self.config.neighbours.sort:
                self.store.reorder(self.nl.sort_permutation(x))
                self._update_fixed_rows()
            self.nl.build(self.store.arrays["x"])
            self.timings["neighbours"] += _time.perf_counter() - t0

    def stable_dt(self) -> float:
        """CFL limit: cfl * min(h / (c + |v|max), sqrt(h / |a|max)), c the fastest signal speed:
        c0 = sqrt(K / rho0), or in a solid with shear modulus G the P-wave speed
        sqrt(c0^2 + 4G / (3 rho0)) (1.74 c0 for the elastic plate)."""
        A = self.store.arrays
        vmax = float(np.sqrt((A["v"] ** 2).sum(axis=1).max()))
        dt = self.h / max(self.signal_speed_max + vmax, 1e-300)
        if self.rates_current:
            amax = float(np.sqrt((A["a"] ** 2).sum(axis=1).max()))
            if amax > 0:
                dt = min(dt, math.sqrt(self.h / amax))
        return self.config.time.cfl * dt

    def step(self, dt: float) -> None:
        self.prepare_step()
        t0 = _time.perf_counter()
        self.integrator.step(self, dt)
        self.timings["integrate"] += _time.perf_counter() - t0
        self.apply_constraints()
        self.step_count += 1

    def apply_constraints(self) -> None:
        """Run the ``constraint`` stage (bounds on the new state, e.g. ``density_floor``).

        The rates of the last evaluation are kept: they belong to the predicted state of the
        step just taken, and a bound changes the state by at most one step's drift.
        """
        for compiled, consts, masks in self.after_step:
            t0 = _time.perf_counter()
            self._run_pass(compiled, consts, masks)
            self.timings[f"pass:{compiled.pass_.stage}"] += _time.perf_counter() - t0

    def check_finite(self) -> None:
        A = self.store.arrays
        for name in ("x", "v", "rho"):
            if not np.all(np.isfinite(A[name])):
                raise RunError(
                    f"the simulation became unstable at t = {self.t:.6g} s (step "
                    f"{self.step_count}): non-finite {name}. Reduce time.dt (CFL limit here "
                    f"~{self.stable_dt():.3g} s) or check the material parameters")
        if np.any(A["rho"] <= 0):
            raise RunError(f"non-positive density at t = {self.t:.6g} s (step {self.step_count}); "
                           f"reduce time.dt")

    def check_speed(self) -> None:
        """Stop with a clear error when a particle moves faster than the largest sound speed.

        Weakly-compressible SPH needs |v| << c0; a particle faster than max c0 is a numerical
        blow-up (it would also force a neighbour-list rebuild at every step and crawl on)."""
        A = self.store.arrays
        v2 = np.einsum("ij,ij->i", A["v"], A["v"])
        k = int(np.argmax(v2))
        cmax = self.c0_max
        if v2[k] > cmax * cmax:
            g = int(A["group"][k])
            x, y = A["x"][k]
            raise RunError(
                f"the simulation became unstable at t = {self.t:.6g} s (step {self.step_count}): "
                f"particle {int(self.store.pid[k])} of body '{self.body_names[g]}' at "
                f"({x:.4g}, {y:.4g}) m moves at {np.sqrt(v2[k]):.3g} m/s, faster than the "
                f"largest sound speed c0 = {cmax:.3g} m/s. Reduce time.dt or dx, or check the "
                f"interaction terms near that point (the output so far is kept, status failed)")

    # ------------------------------------------------------------------ diagnostics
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
        fluid = A["phase"] == PHASES.index("fluid")
        xs = A["x"][fluid]
        for k, xg in enumerate(self.gauge_x):
            y = np.sort(xs[np.abs(xs[:, 0] - xg) <= self.dx, 1])
            if y.size == 0:
                continue
            gaps = np.flatnonzero(np.diff(y) > 2.0 * self.dx)
            top = y[gaps[0]] if gaps.size else y[-1]
            out[k] = top + 0.5 * self.dx
        return out

    def total_momentum(self) -> np.ndarray:
        A = self.store.arrays
        return (A["m"][:, None] * A["v"]).sum(axis=0)

    def integrated_names(self) -> list[tuple[str, str]]:
        return [("x", "v")] + self.integrated


def hook_has_impls(pm, name: str) -> bool:
    return pm is not None and bool(getattr(pm.hook, name).get_hookimpls())


def run(config, out: str | Path | None = None, bodies: list[Body] | None = None,
        overwrite: bool = False, progress: bool | str | None = None, registry=None,
        plugin_manager=None):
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
    """
    from .runner import run_simulation

    if not hasattr(config, "enabled_terms"):
        from .config import load_config

        config = load_config(config, registry=registry)
    return run_simulation(config, out=out, bodies=bodies, overwrite=overwrite,
                          progress=progress, registry=registry, plugin_manager=plugin_manager)
