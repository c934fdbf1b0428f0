"""``check_term``: one term's pass against its naive reference, plus a momentum check."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from .case import TinyCase, evaluate, tiny_case


@dataclass
class FieldError:
    """How far one field is from its reference.

    Attributes
    ----------
    max_abs : float
        ``max |got - expected|`` over all particles and components.
    scale : float
        ``max |expected|``.
    worst : int
        Particle id of the worst mismatch (relative to the tolerance).
    """

    max_abs: float
    scale: float
    worst: int

    @property
    def relative(self) -> float:
        """``max_abs / scale`` (0 when both are 0, inf when only the reference is 0)."""
        if self.scale > 0:
            return self.max_abs / self.scale
        return 0.0 if self.max_abs == 0 else float("inf")


@dataclass
class TermCheck:
    """What :func:`check_term` measured (it raised if something did not match).

    Attributes
    ----------
    term : str
        Registered name of the term.
    gradient : str
        Kernel gradient handed to the reference: ``"plain"``, ``"corrected"`` or ``"symmetric"``.
    fields : dict of str to FieldError
        One entry per compared field.
    momentum_residual : float or None
        ``max_k |sum_i m_i a_ik| / sum_i m_i |a_ik|`` over the components k; None when the term
        does not produce ``a``.
    simulation : hydrosph.Simulation
        The evaluated simulation, for further assertions.
    """

    term: str
    gradient: str
    fields: dict[str, FieldError] = field(default_factory=dict)
    momentum_residual: float | None = None
    simulation: Any = None


def _resolve(term, plugins):
    """(name, class, registry, plugin manager) of a term class or registered name."""
    from ..pluginmanager import build_registry, default_registry, make_plugin_manager

    if plugins:
        pm = make_plugin_manager(extra_plugins=list(plugins), autoload=False)
        reg = build_registry(pm)
    else:
        pm, reg = default_registry()
    name = term if isinstance(term, str) else getattr(term, "name", None)
    entry = reg.terms.get(name) if isinstance(name, str) else None
    if entry is None:
        raise ValueError(
            f"check_term: term {term!r} is not registered; pass the module (or object) with its "
            f"hydrosph_register_terms hook as plugins=[...]"
            f"{reg.silent_hint('hydrosph_register_terms')}")
    if not isinstance(term, str) and entry.obj is not term:
        raise ValueError(
            f"check_term: the name '{name}' belongs to {entry.obj!r} from plugin "
            f"'{entry.plugin}', not to {term!r}")
    return name, entry.obj, reg, pm


def _gradient(cls, params: dict, kgc) -> str:
    """The gradient the term sees with this ``kgc`` option (and the one to give the reference)."""
    if kgc is False:
        return "plain"
    if isinstance(kgc, str):
        if cls.kind() != "pair":
            raise ValueError(f"check_term: '{cls.name}' is a particle term; kgc={kgc!r} "
                             f"selects a pair term's gradient, use kgc=True")
        return kgc
    if kgc is not True:
        raise ValueError(f"check_term: kgc must be True, False or a gradient name, got {kgc!r}")
    if cls.kind() != "pair":
        return "corrected"
    choice = params.get("gradient", "default")
    return cls.gradient if choice == "default" else choice


def _terms(name: str, params: dict, with_terms: dict | None, kgc) -> dict:
    """The config's ``terms:``: the term, the terms it needs, and the corrector."""
    out = {k: dict(v) for k, v in (with_terms or {}).items()}
    mine = dict(params)
    if isinstance(kgc, str):
        mine["gradient"] = kgc
    out[name] = mine
    if kgc is not False:
        out.setdefault("kgc", {})
    return out


def _compare(term: str, field_name: str, got, expected, rtol: float, atol) -> FieldError:
    """Compare one field like ``numpy.testing.assert_allclose``; raise naming the worst particle."""
    expected = np.asarray(expected, dtype=float)
    if expected.size == got.size and expected.shape != got.shape:
        expected = expected.reshape(got.shape)  # e.g. (n, 2, 2) tensors stored as (n, 4)
    if expected.shape != got.shape:
        raise ValueError(f"check_term: term '{term}', field '{field_name}': the reference has "
                         f"shape {expected.shape}, the field {got.shape}")
    err = np.abs(got - expected)
    scale = float(np.abs(expected).max()) if expected.size else 0.0
    tol = (rtol * scale if atol is None else atol) + rtol * np.abs(expected)
    excess = np.where(np.isnan(err), np.inf, err - tol)
    flat = int(np.argmax(excess))
    pid, *comp = (int(k) for k in np.unravel_index(flat, got.shape))
    result = FieldError(float(err.max()) if err.size else 0.0, scale, pid)
    if excess.flat[flat] > 0:
        bad = int((excess > 0).sum())
        where = f"particle {pid}" + (f" (component {', '.join(map(str, comp))})" if comp else "")
        raise AssertionError(
            f"check_term: term '{term}', field '{field_name}': {bad} of {got.size} values differ "
            f"from the reference; worst at {where}: got {float(got.flat[flat]):.10g}, expected "
            f"{float(expected.flat[flat]):.10g}, |error| {err.flat[flat]:.3g} (max |reference| "
            f"{scale:.3g}, rtol {rtol:g}, atol {rtol * scale if atol is None else atol:.3g})")
    return result


def _fields(name: str, cls, sim, expected: dict, rtol: float, atol, allow_zero: bool) -> dict:
    """Compare every field of the reference with the simulation, in particle-id order."""
    produced = (*cls.writes, *cls.overrides, *cls.accumulates)
    missing = [f for f in produced if f not in expected]
    if missing:
        raise ValueError(f"check_term: the reference for term '{name}' returns no "
                         f"{', '.join(missing)} (it produces {', '.join(produced)})")
    out = {}
    for field_name, want in expected.items():
        if field_name not in sim.store.arrays:
            raise ValueError(f"check_term: the reference for term '{name}' returns "
                             f"'{field_name}', which is not a field of the simulation")
        err = _compare(name, field_name, sim.store.by_id(field_name), want, rtol, atol)
        if err.scale == 0 and not allow_zero:
            raise AssertionError(f"check_term: term '{name}', field '{field_name}': the reference "
                                 f"is zero everywhere, so the check proves nothing; use a case "
                                 f"where the term acts, or allow_zero=True")
        out[field_name] = err
    return out


def _evaluate_with(loop: str, terms: dict, case, reg, pm, config: dict | None):
    """The case evaluated once with this pair loop; a declared pair symmetry that the set-up
    probe finds broken (:func:`hydrosph.engine.checks.check_symmetries`) fails the check."""
    from ..engine.checks import SymmetryError

    extra = dict(config or {})
    extra["neighbours"] = {**extra.get("neighbours", {}), "pairs": loop}
    try:
        return evaluate(terms, case.bodies, tau=case.tau, registry=reg, plugin_manager=pm,
                        **extra)
    except SymmetryError as exc:
        raise AssertionError(f"check_term: term '{exc.term}' declared {exc.symmetry}, is not: "
                             f"{exc} [neighbours.pairs: {loop}]") from None


def _declaration(name: str, sim, loop: str) -> str:
    """Where the gather loop matched and the half-pair one does not, for a term (or companion)
    the half-pair driver calls once per pair: the declared symmetry is the cause."""
    if loop == PAIR_LOOPS[0]:
        return ""
    once = [t for t in sim.plan.terms if t.config_key == name and sim.plan.evaluated_once(t)]
    if not once:
        return ""
    t = once[0]
    sym = t.cls.pair_symmetry
    return (f"check_term: term '{t.name}' declared {sym}, is not: its pair body matches the "
            f"reference in the gather loop, not in the half-pair loop, which calls it once per "
            f"pair and gives row j {'+' if sym == 'symmetric' else '-'}w_i S_ij "
            f"(pair_symmetry '{sym}'); declare 'mirror' (called from both sides) or fix the "
            f"body. ")


def _momentum(sim) -> tuple[float, int]:
    """Residual ``|sum m a| / sum m |a|`` (worst component) and that component."""
    m, a = sim.store.by_id("m"), sim.store.by_id("a")
    total = np.abs((m[:, None] * a).sum(axis=0))
    scale = (m[:, None] * np.abs(a)).sum(axis=0)
    rel = np.where(scale > 0, total / np.where(scale > 0, scale, 1.0), 0.0)
    k = int(np.argmax(rel))
    return float(rel[k]), k


#: Both pair loops of the engine are checked: the gather form, then the half-pair driver
#: (the default, so the reported simulation is a default one).
PAIR_LOOPS = ("gather", "half")


def check_term(term, reference: Callable, *, params: dict | None = None,
               with_terms: dict | None = None, kgc: bool | str = False,
               case: TinyCase | None = None, plugins=(), rtol: float = 1e-10,
               atol: float | None = None, conserves_momentum: bool = False,
               momentum_tol: float = 1e-12, allow_zero: bool = False,
               config: dict | None = None) -> TermCheck:
    """Evaluate one term on a tiny case and compare every field it produces with a reference,
    with each pair loop of the engine (``neighbours.pairs``: gather, half).

    Parameters
    ----------
    term : str or Term subclass
        A registered term name, or the class. A class not in the default registry (built-ins
        and installed entry points) needs ``plugins``.
    reference : callable
        ``reference(case, grads) -> {field name: expected array}`` in particle-id order, with
        ``grads`` the :class:`~hydrosph.testing.case.Pairs` of ``case`` under the term's
        gradient. Must cover the term's ``writes``, ``overrides`` and ``accumulates``; other
        fields it returns (e.g. ``p`` of a term in ``with_terms``) are compared too.
    params : dict, optional
        The term's parameters (as under ``terms.<name>`` in YAML).
    with_terms : dict, optional
        Other terms the term needs, ``{name: params}`` (e.g. ``{"eos": {}}`` for ``p``).
    kgc : bool or {"plain", "corrected", "symmetric"}
        False: no corrector. True: enable ``kgc`` (defaults) and give the reference the gradient
        the term uses (its ``gradient`` param, else its class default; ``"corrected"`` for a
        particle term). A gradient name: enable ``kgc`` and set the term's ``gradient`` to it.
        The corrector may also be enabled, with params, as ``with_terms["kgc"]`` (that means
        at least kgc=True; its ``min_determinant`` reaches the reference's geometry too).
    case : TinyCase, optional
        Default ``tiny_case()``. Its ``tau`` is always set in the simulation.
    plugins : sequence
        Modules or objects with ``hydrosph_register_terms``; registered with the built-ins
        through ``make_plugin_manager(extra_plugins=plugins, autoload=False)``.
    rtol, atol : float
        A value passes when ``|got - expected| <= atol + rtol |expected|``; ``atol`` defaults
        to ``rtol * max |expected|`` per field.
    conserves_momentum : bool
        Also require ``|sum_i m_i a_i| <= momentum_tol * sum_i m_i |a_i|`` per component
        (``a`` as evaluated: the terms in ``with_terms`` add to it too).
    momentum_tol : float
        Tolerance of the momentum check.
    allow_zero : bool
        Accept a reference that is zero everywhere (by default that fails: the check would
        pass for a term that does nothing).
    config : dict, optional
        Top-level config keys that replace those of :func:`~hydrosph.testing.base_config`,
        each whole (a shallow ``dict.update``): ``{"materials": {...}}`` replaces all three
        materials, so name every material the case's bodies use; ``neighbours`` is merged
        (each run sets its ``pairs``); ``terms`` is refused (use ``params``/``with_terms``).
        E.g. water for both bodies of ``tiny_case(two_bodies=True)``:
        ``config={"materials": {"solid": {"type": "fluid", "density": 1000.0,
        "sound_speed": 50.0}, "soft": {"type": "fluid", "density": 1000.0,
        "sound_speed": 50.0}}}``. For one fluid body next to a solid, ``tiny_case(fluid=True,
        two_bodies=True)`` needs no override (material ``"water"``).

    Returns
    -------
    TermCheck
        Per-field errors, the momentum residual and the simulation.

    Raises
    ------
    AssertionError
        A field differs from the reference (the message names the term, the field, the worst
        particle, the error and the pair loop; where only the half-pair loop differs and the
        term is called there once per pair, it says the declared ``pair_symmetry`` does not
        hold: "declared antisymmetric, is not"), a reference is zero everywhere, or momentum
        is not conserved.
    ValueError
        The term is not registered, or ``reference`` misses a field the term produces.
    """
    name, cls, reg, pm = _resolve(term, plugins)
    params = dict(params or {})
    case = case if case is not None else tiny_case()
    if kgc is False and "kgc" in (with_terms or {}):
        kgc = True  # the corrector is on: the term uses its gradient
    gradient = _gradient(cls, params, kgc)
    if conserves_momentum and "a" not in cls.accumulates:
        raise ValueError(f"check_term: term '{name}' does not accumulate 'a'; "
                         f"conserves_momentum needs an acceleration")
    if "terms" in (config or {}):
        raise ValueError("check_term: config= sets the other top-level keys; give the terms "
                         "as params= (the term's) and with_terms= (the others)")
    terms = _terms(name, params, with_terms, kgc)
    min_det = terms.get("kgc", {}).get("min_determinant", 0.7)
    expected = reference(case, case.pairs(gradient, min_det=min_det))
    for loop in PAIR_LOOPS:  # the last one's simulation is reported
        sim = _evaluate_with(loop, terms, case, reg, pm, config)
        try:
            fields = _fields(name, cls, sim, expected, rtol, atol, allow_zero)
        except AssertionError as exc:
            raise AssertionError(f"{_declaration(name, sim, loop)}{exc} "
                                 f"[neighbours.pairs: {loop}]") from None
    report = TermCheck(name, gradient, simulation=sim, fields=fields)
    if "a" in cls.accumulates:
        report.momentum_residual, k = _momentum(sim)
        if conserves_momentum and not report.momentum_residual <= momentum_tol:
            raise AssertionError(
                f"check_term: term '{name}' does not conserve momentum: |sum m a| is "
                f"{report.momentum_residual:.3g} of sum m |a| in component {'xy'[k]} "
                f"(momentum_tol {momentum_tol:g})")
    return report
