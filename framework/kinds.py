"""Base classes of the plugin kinds other than terms, and the checks made when one registers.

A kernel, material, case or integrator may subclass the base here or merely provide the same
attributes (a protocol); either way the registry checks it when it registers, so a defect is
reported at start-up with the plugin's name, not as an ``AttributeError`` in the middle of a
run. Terms have their own contract in :mod:`hydrosph.terms`.
"""

from __future__ import annotations

import inspect
import math
from typing import Any, ClassVar, Literal, get_args, get_origin

from .errors import PluginError
from .fields import PHASES
from .params import Params


class Kernel:
    """A smoothing kernel (2D): ``w(r, h)`` and ``dwdr(r, h)``, zero beyond ``support * h``.

    ``w`` and ``dwdr`` must be ``numba.njit(inline="always")`` functions defined at module
    level (the generated passes import and inline them)."""

    type: ClassVar[str] = ""
    support: ClassVar[float] = 2.0
    w: ClassVar[Any] = None
    dwdr: ClassVar[Any] = None


class Material:
    """A material model: per-particle properties from YAML parameters.

    ``Params`` is a :class:`hydrosph.params.Params` subclass with a field
    ``type: Literal["<type>"] = "<type>"`` (the YAML tag); ``phase`` is one of
    :data:`hydrosph.fields.PHASES`; ``properties(params)`` returns the per-particle values by
    field name and must include ``rho0`` [kg m-3] and ``c0`` [m s-1]; ``fields`` declares
    material fields (role ``state``, e.g. the shear modulus ``G``).
    """

    type: ClassVar[str] = ""
    phase: ClassVar[str] = "solid"
    Params: ClassVar[type[Params]] = Params
    fields: ClassVar[tuple] = ()

    @classmethod
    def properties(cls, params) -> dict[str, float]:
        raise NotImplementedError

    @classmethod
    def sound_speed(cls, params) -> float:
        """The reference sound speed c0 [m s-1] (Eq 8): the bound of a sane particle speed."""
        return float(cls.properties(params)["c0"])

    @classmethod
    def signal_speed(cls, params) -> float:
        """The fastest wave [m s-1], which sets the CFL limit. Default: c0."""
        return cls.sound_speed(params)


class Case:
    """A geometry generator: ``build(params, dx) -> hydrosph.CaseGeometry``.

    ``Params`` as for materials (``type: Literal["<type>"]``, the YAML ``case.type``).
    Optionally ``estimate(params, dx) -> hydrosph.CaseEstimate``: the bodies ``build`` would
    make (name, material, particle count, the fewest particles across) and the largest initial
    speed, in closed form, without building anything; the preflight
    (:func:`hydrosph.runs.preflight.preflight`) and ``hydrosph validate`` use it to refuse a run
    that cannot fit in memory or resolve a body before a single particle is made. A case
    without it (or whose ``estimate`` returns None) is built to be counted.
    Optionally the data ``hydrosph compare`` checks a run against (:mod:`hydrosph.results.references`):
    ``reference_curves`` (:class:`~hydrosph.results.references.ReferenceCurve`), ``reference_targets``
    (:class:`~hydrosph.results.references.Targets`) and ``reference_folder`` (default: ``reference/``
    next to the case's module)."""

    type: ClassVar[str] = ""
    Params: ClassVar[type[Params]] = Params
    reference_curves: ClassVar[tuple] = ()
    reference_targets: ClassVar[Any] = None
    reference_folder: ClassVar[Any] = None

    @classmethod
    def build(cls, params, dx: float):
        raise NotImplementedError

    @classmethod
    def estimate(cls, params, dx: float):
        """The :class:`hydrosph.CaseEstimate` of ``build(params, dx)``, or None (the default:
        the preflight builds the geometry to count it). Must be cheap for any dx > 0."""
        return None


class Integrator:
    """A time integrator, instantiated without arguments: ``step(self, sim, dt)`` advances
    ``sim.f.x`` with ``sim.drift_velocity()`` and every ``(state, rate)`` pair of
    ``sim.integrated``, calling ``sim.evaluate()`` for the rates (it sets
    ``sim.rates_current``; set it to False when the stored rates do not belong to the new
    state).

    ``subcycles_solids = True`` declares that it sub-cycles the elastic solids: the simulation then
    builds the solids' sub-plan (``sim.solid``: :class:`hydrosph.engine.subcycle.SolidSubstep`,
    ``sim.solid_substeps(dt)``), takes the loop's step from the other particles' CFL limit
    and steps at ``time.dt`` (a single-rate integrator steps at ``time.dt /
    time.solid_substeps``). State an integrator keeps between steps goes into checkpoints
    through ``checkpoint_state()`` (JSON; back with ``restore_state``) and
    ``checkpoint_arrays()`` (name -> array; back with ``restore_arrays``), so that a resumed
    run continues bit-identically."""

    type: ClassVar[str] = ""
    subcycles_solids: ClassVar[bool] = False

    def step(self, sim, dt: float) -> None:
        raise NotImplementedError


def sub_cycled(subcycles_solids: bool, phases) -> bool:
    """Whether a run sub-cycles its solids: its integrator does (``subcycles_solids``) and it
    has solid bodies next to other bodies (with no solid, or only solids, every particle steps
    alike). The preflight and the simulation both decide with this."""
    phases = set(phases)
    return bool(subcycles_solids) and "solid" in phases and phases != {"solid"}


def _fail(kind: str, cls, plugin: str, what: str) -> PluginError:
    name = getattr(cls, "type", None) or getattr(cls, "__name__", repr(cls))
    return PluginError(f"{kind} '{name}' from plugin '{plugin}' {what} (see hydrosph.kinds."
                       f"{kind.title()} and docs/plugin-author.md)")


def _check_type(kind: str, cls, plugin: str) -> None:
    if not isinstance(cls, type):
        raise _fail(kind, cls, plugin, "must be a class")
    name = getattr(cls, "type", None)
    if not isinstance(name, str) or not name.isidentifier():
        raise _fail(kind, cls, plugin, f"needs a snake_case `type` (got {name!r})")


def _check_params(kind: str, cls, plugin: str) -> None:
    model = getattr(cls, "Params", None)
    if not (isinstance(model, type) and issubclass(model, Params)):
        raise _fail(kind, cls, plugin, "needs `Params`, a subclass of hydrosph.params.Params")
    tag = model.model_fields.get("type")
    if tag is None or tag.default != cls.type or get_origin(tag.annotation) is not Literal \
            or get_args(tag.annotation) != (cls.type,):
        raise _fail(kind, cls, plugin, f"needs a Params field `type: Literal[{cls.type!r}] = "
                    f"{cls.type!r}` (the YAML tag)")


#: the base classes' placeholders: a subclass must replace them
_PLACEHOLDERS = {}


def _placeholder(fn) -> bool:
    return getattr(fn, "__func__", fn) in _PLACEHOLDERS.values()


def _check_callable(kind: str, cls, plugin: str, name: str, nargs: int) -> None:
    fn = getattr(cls, name, None)
    if not callable(fn) or _placeholder(fn):
        raise _fail(kind, cls, plugin, f"needs `{name}` (the base class only declares it)"
                    if callable(fn) else f"needs a callable `{name}`")
    try:
        inspect.signature(fn).bind(*range(nargs))
    except TypeError:
        raise _fail(kind, cls, plugin, f"`{name}` must accept {nargs} argument(s)") from None


def check_signature(fn, nargs: int) -> bool:
    """Whether a (jitted) function accepts ``nargs`` positional arguments."""
    try:
        inspect.signature(getattr(fn, "py_func", fn)).bind(*range(nargs))
    except (TypeError, ValueError):
        return False
    return True


def check_kernel(cls, plugin: str) -> None:
    _check_type("kernel", cls, plugin)
    support = getattr(cls, "support", None)
    if not (isinstance(support, (int, float)) and math.isfinite(support) and support > 0):
        raise _fail("kernel", cls, plugin, f"needs a positive `support` in units of h (got "
                    f"{support!r})")
    for name in ("w", "dwdr"):
        fn = getattr(cls, name, None)
        if not hasattr(fn, "py_func"):
            raise _fail("kernel", cls, plugin, f"needs `{name}(r, h)` as a numba.njit function")
        if not check_signature(fn, 2):
            raise _fail("kernel", cls, plugin, f"`{name}` must take (r, h)")


def check_material(cls, plugin: str) -> None:
    _check_type("material", cls, plugin)
    _check_params("material", cls, plugin)
    if getattr(cls, "phase", None) not in PHASES:
        raise _fail("material", cls, plugin, f"has phase {getattr(cls, 'phase', None)!r}; use "
                    f"one of {', '.join(PHASES)}")
    for name in ("properties", "sound_speed", "signal_speed"):
        if name == "properties" or hasattr(cls, name):  # the speeds are optional
            _check_callable("material", cls, plugin, name, 1)


def material_properties(cls, params, catalogue, plugin: str = "?") -> dict[str, float]:
    """``cls.properties(params)``, checked: numbers, ``rho0`` and ``c0`` included, every key a
    field of the catalogue (a defect is a PluginError naming the material)."""
    props = cls.properties(params)
    if not isinstance(props, dict):
        raise _fail("material", cls, plugin, f"properties() must return a dict of field name -> "
                    f"number, not {type(props).__name__}")
    missing = [k for k in ("rho0", "c0") if k not in props]
    unknown = [k for k in props if k not in catalogue]
    bad = [k for k, v in props.items() if isinstance(v, bool) or not isinstance(v, (int, float))
           or not math.isfinite(v)]
    for problem, names in (("lacks", missing), ("returns unknown field(s)", unknown),
                           ("returns non-numbers or non-finite values for", bad)):
        if names:
            raise _fail("material", cls, plugin, f"properties() {problem} {', '.join(names)} "
                        f"(it must give rho0 [kg m-3], c0 [m s-1] and only declared fields)")
    return props


def material_speeds(cls, params) -> tuple[float, float]:
    """(sound speed c0, fastest signal speed) [m s-1] of a material, with the defaults of
    :class:`Material` for a material class that does not define them."""
    sound = getattr(cls, "sound_speed", None)
    c0 = float(sound(params)) if sound else float(cls.properties(params)["c0"])
    signal = getattr(cls, "signal_speed", None)
    return c0, (float(signal(params)) if signal else c0)


def check_case(cls, plugin: str) -> None:
    _check_type("case", cls, plugin)
    _check_params("case", cls, plugin)
    _check_callable("case", cls, plugin, "build", 2)
    if getattr(cls, "estimate", None) is not None:  # optional
        _check_callable("case", cls, plugin, "estimate", 2)


_PLACEHOLDERS.update(material=Material.properties.__func__, case=Case.build.__func__,
                     integrator=Integrator.step)


def check_integrator(cls, plugin: str) -> None:
    _check_type("integrator", cls, plugin)
    try:
        inspect.signature(cls).bind()
    except TypeError:
        raise _fail("integrator", cls, plugin, "must be instantiable without arguments") from None
    _check_callable("integrator", cls(), plugin, "step", 2)
