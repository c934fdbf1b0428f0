"""Registries handed to the ``hydrosph_register_*`` hooks. Duplicate names are errors."""

from __future__ import annotations

from dataclasses import dataclass, field

from . import kinds
from .errors import PluginError
from .fields import TENSOR2, FieldCatalogue, core_catalogue
from .terms import AFTER_STEP, REFRESHED, STAGE_KIND, PairTerm, ParticleTerm, Term, TermParams


@dataclass
class Entry:
    name: str
    obj: type
    plugin: str


@dataclass
class Registry:
    """Everything plugins registered: terms, materials, cases, kernels, integrators, fields."""

    terms: dict[str, Entry] = field(default_factory=dict)
    materials: dict[str, Entry] = field(default_factory=dict)
    cases: dict[str, Entry] = field(default_factory=dict)
    kernels: dict[str, Entry] = field(default_factory=dict)
    integrators: dict[str, Entry] = field(default_factory=dict)
    fields: FieldCatalogue = field(default_factory=core_catalogue)
    current_plugin: str = "?"
    #: plugins that were loaded but registered nothing and observe nothing (no hook
    #: implementation found: an undecorated or misnamed hook), named in "unknown" messages
    silent_plugins: list[str] = field(default_factory=list)

    # ------------------------------------------------------------------ helpers
    def _add(self, table: dict, kind: str, name: str, obj: type) -> None:
        if not name or not isinstance(name, str) or not name.isidentifier():
            raise PluginError(f"{kind} {obj!r} from plugin '{self.current_plugin}' needs a "
                              f"snake_case name (got {name!r})")
        if name in table:
            raise PluginError(
                f"{kind} '{name}' is registered twice: by plugin '{table[name].plugin}' and by "
                f"plugin '{self.current_plugin}'; rename one of them or block a plugin with "
                f"HYDROSPH_BLOCK_PLUGINS"
            )
        table[name] = Entry(name, obj, self.current_plugin)

    # ------------------------------------------------------------------ public API
    def add_term(self, cls: type[Term]) -> None:
        """Register a :class:`~hydrosph.terms.Term` subclass (its companions come along)."""
        _check_term(cls, self.current_plugin)
        for spec in cls.fields:
            self.fields.add(spec, owner=f"term '{cls.name}'")
        for comp in cls.companions:
            _check_term(comp, self.current_plugin)
            for spec in comp.fields:
                self.fields.add(spec, owner=f"term '{comp.name}'")
        self._add(self.terms, "term", cls.name, cls)

    def add_material(self, cls) -> None:
        """Register a material (:class:`hydrosph.kinds.Material` or the same attributes)."""
        kinds.check_material(cls, self.current_plugin)
        for spec in getattr(cls, "fields", ()):
            self.fields.add(spec, owner=f"material '{cls.type}'")
        self._add(self.materials, "material", cls.type, cls)

    def add_case(self, cls) -> None:
        """Register a case (:class:`hydrosph.kinds.Case` or the same attributes)."""
        kinds.check_case(cls, self.current_plugin)
        self._add(self.cases, "case", cls.type, cls)

    def add_kernel(self, cls) -> None:
        """Register a kernel (:class:`hydrosph.kinds.Kernel` or the same attributes)."""
        kinds.check_kernel(cls, self.current_plugin)
        self._add(self.kernels, "kernel", cls.type, cls)

    def add_integrator(self, cls) -> None:
        """Register an integrator (:class:`hydrosph.kinds.Integrator` or the same attributes)."""
        kinds.check_integrator(cls, self.current_plugin)
        self._add(self.integrators, "integrator", cls.type, cls)

    def size(self) -> int:
        """How many objects of every kind are registered."""
        return sum(len(t) for t in (self.terms, self.materials, self.cases, self.kernels,
                                    self.integrators))

    def silent_hint(self, hook: str) -> str:
        """'' or, when plugins registered nothing, a parenthesis naming them and ``hook``, for
        a message about an unknown term, material, case, kernel or integrator name."""
        names = self.silent_plugins
        if not names:
            return ""
        one = len(names) == 1
        return (f" (plugin{'' if one else 's'} {', '.join(repr(n) for n in names)} "
                f"{'was' if one else 'were'} loaded but registered nothing: does "
                f"{'it' if one else 'each'} define {hook} decorated with @hydrosph.hookimpl?)")

    def check_fields(self) -> None:
        """After all plugins registered: every declared field exists and has the right role,
        and every term named in ``reads_params`` is registered."""
        for entry in self.terms.values():
            for cls in (entry.obj, *entry.obj.companions):
                for other in cls.reads_params:
                    if other not in self.terms:
                        raise PluginError(
                            f"term '{cls.name}' (plugin '{entry.plugin}') reads_params names "
                            f"'{other}', which is not a registered term (a typo, or its plugin "
                            f"is blocked or not installed); registered: "
                            f"{', '.join(sorted(self.terms))}")
                self._check_known(cls, entry.plugin)
                self._check_roles(cls)
                self._check_constraint(cls)

    def _check_known(self, cls, plugin: str) -> None:
        for attr in ("reads", "writes", "overrides", "constrains", "accumulates"):
            for name in getattr(cls, attr):
                if name not in self.fields:
                    raise PluginError(
                        f"term '{cls.name}' (plugin '{plugin}') {attr} unknown field "
                        f"'{name}'; declare it in the term's `fields` or use one of: "
                        f"{', '.join(sorted(self.fields.names()))}")

    def _check_roles(self, cls) -> None:
        for name in (*cls.writes, *cls.overrides):
            if self.fields[name].role != "derived":
                raise PluginError(
                    f"term '{cls.name}' writes '{name}', a {self.fields[name].role} field; a "
                    f"term may write only derived fields (add into accumulators with "
                    f"`accumulates`)")
        if cls.accumulates and cls.stage in REFRESHED:
            raise PluginError(
                f"term '{cls.name}' (stage {cls.stage}) accumulates into "
                f"{', '.join(cls.accumulates)}; the {' and '.join(REFRESHED)} stages are re-run "
                f"before each output frame, so their terms may only write derived fields - "
                f"move it to stage interaction or external")
        for name in cls.accumulates:
            if self.fields[name].role != "accumulator":
                raise PluginError(
                    f"term '{cls.name}' accumulates into '{name}', which is not an "
                    f"accumulator field; declare it under `writes` instead")
        corr = cls.gradient_correction
        if corr is not None and (corr not in cls.writes or self.fields[corr].components != TENSOR2):
            raise PluginError(
                f"term '{cls.name}': gradient_correction {corr!r} must be a field the term "
                f"writes, with the components {', '.join(TENSOR2)} (the matrix L of Eq 15)")

    def _check_constraint(self, cls) -> None:
        """Constraint terms (run after each step) rewrite state fields and nothing else."""
        after = cls.stage in AFTER_STEP
        if cls.constrains and not after:
            raise PluginError(
                f"term '{cls.name}' (stage {cls.stage}) constrains "
                f"{', '.join(cls.constrains)}; only a term of stage {AFTER_STEP[0]} (run after "
                f"each time step) may rewrite state fields")
        if not after:
            return
        out = (*cls.writes, *cls.overrides, *cls.accumulates)
        if out:
            raise PluginError(
                f"term '{cls.name}' (stage {cls.stage}) produces {', '.join(out)}; a constraint "
                f"runs after the step, outside the rate evaluation, and may only rewrite the "
                f"state fields it lists in `constrains`")
        for name in (*cls.constrains, *cls.reads):
            role = self.fields[name].role
            if role != "state":
                what = "constrains" if name in cls.constrains else "reads"
                raise PluginError(
                    f"term '{cls.name}' (stage {cls.stage}) {what} '{name}', a {role} field; "
                    f"a constraint sees the new state only, so it may use state fields only")


def _check_term(cls, plugin: str) -> None:
    if not (isinstance(cls, type) and issubclass(cls, Term)):
        raise PluginError(f"plugin '{plugin}' registered {cls!r}, which is not a Term subclass")
    if cls.stage not in STAGE_KIND:
        raise PluginError(f"term '{cls.name}' (plugin '{plugin}') has unknown stage "
                          f"{cls.stage!r}; use one of {', '.join(STAGE_KIND)}")
    kind = STAGE_KIND[cls.stage]
    if kind == "pair" and not (issubclass(cls, PairTerm) and _jitted(cls.pair)):
        raise PluginError(f"term '{cls.name}' (plugin '{plugin}') is in pair stage "
                          f"'{cls.stage}' and must be a PairTerm with `pair` a "
                          f"numba.njit(inline='always') function")
    if kind == "particle" and not (issubclass(cls, ParticleTerm) and _jitted(cls.particle)):
        raise PluginError(f"term '{cls.name}' (plugin '{plugin}') is in particle stage "
                          f"'{cls.stage}' and must be a ParticleTerm with `particle` a "
                          f"numba.njit(inline='always') function")
    if kind == "pair" and cls.finish is not None and not _jitted(cls.finish):
        raise PluginError(f"term '{cls.name}' (plugin '{plugin}'): `finish` must be a "
                          f"numba.njit(inline='always') function")
    _check_arity(cls, kind, plugin)
    if kind == "pair":
        _check_symmetry(cls, plugin)
    if not (isinstance(cls.Params, type) and issubclass(cls.Params, TermParams)):
        raise PluginError(f"term '{cls.name}': Params must subclass hydrosph.terms.TermParams")
    for other in cls.reads_params:
        if not (isinstance(other, str) and other.isidentifier()):
            raise PluginError(f"term '{cls.name}': reads_params must list term names "
                              f"(got {other!r})")


SYMMETRIES = ("mirror", "symmetric", "antisymmetric", "gather")


def _check_symmetry(cls, plugin: str) -> None:
    """``pair_symmetry`` is one of SYMMETRIES; ``pair_weight`` names read fields ("m",
    "m/rho") and is declared with a symmetry."""
    where = f"term '{cls.name}' (plugin '{plugin}')"
    if cls.pair_symmetry not in SYMMETRIES:
        raise PluginError(f"{where}: pair_symmetry {cls.pair_symmetry!r} is not one of "
                          f"{', '.join(SYMMETRIES)}")
    wgt = cls.pair_weight
    if cls.pair_symmetry in ("symmetric", "antisymmetric") and not wgt:
        raise PluginError(f"{where}: a declared pair_symmetry needs pair_weight (the other "
                          f"particle's weight its body leaves out, e.g. \"m\"; see "
                          f"docs/plugin-author.md)")
    if wgt is None:
        return
    names = wgt.split("/") if isinstance(wgt, str) else []
    if not 1 <= len(names) <= 2 or not all(n.isidentifier() for n in names):
        raise PluginError(f"{where}: pair_weight {wgt!r} must be a field name or a ratio of "
                          f"two (\"m\", \"m/rho\")")
    missing = [n for n in names if n not in cls.reads]
    if missing:
        raise PluginError(f"{where}: pair_weight {wgt!r} uses {', '.join(missing)}, which "
                          f"the term does not list in `reads`")


#: the arguments of each body the generated drivers call
SIGNATURES = {"pair": "i, j, xij, yij, r, w, gx, gy, f, c", "particle": "i, f, c",
              "finish": "i, sums, f, c"}


def _check_arity(cls, kind: str, plugin: str) -> None:
    bodies = [("pair", cls.pair), ("finish", cls.finish)] if kind == "pair" else \
        [("particle", cls.particle)]
    for what, fn in bodies:
        n = SIGNATURES[what].count(",") + 1
        if fn is not None and not kinds.check_signature(fn, n):
            raise PluginError(f"term '{cls.name}' (plugin '{plugin}'): `{what}` must take "
                              f"{n} arguments ({SIGNATURES[what]})")


def _jitted(fn) -> bool:
    """A numba dispatcher (what the generated passes can import and inline)."""
    return fn is not None and hasattr(fn, "py_func")
