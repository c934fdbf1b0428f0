"""Builds an immutable plan from the enabled terms' declarations.

The order is derived, never hand-written: the fixed stages run in order (see
:data:`hydrosph.terms.STAGES`); inside a particle stage terms are sorted so that every producer
runs before its readers (stdlib ``graphlib``, which also names the actual cycle); all terms of a
pair stage share one pass over the neighbours. :func:`build_plan` runs one named check after the
other and refuses to build a plan - naming the term and the field - when a requirement is not
provided, two terms own one field, an override has no earlier owner or a reader in between, a
read field has no producer or one that runs too late, or a cycle exists.
"""

from __future__ import annotations

import graphlib
from dataclasses import dataclass

from ..errors import PlanError
from ..registry import Registry
from ..terms import STAGE_KIND, STAGE_ORDER, STAGES, Term, TermParams


@dataclass(frozen=True)
class ActiveTerm:
    cls: type[Term]
    params: TermParams
    config_key: str  # the `terms.<key>` that enabled it (a companion shares its parent's)

    @property
    def name(self) -> str:
        return self.cls.name

    @property
    def stage(self) -> str:
        return self.cls.stage


@dataclass(frozen=True)
class Pass:
    stage: str
    kind: str
    terms: tuple[ActiveTerm, ...]


@dataclass(frozen=True)
class Plan:
    passes: tuple[Pass, ...]
    provided: frozenset[str]
    fields: object  # FieldCatalogue
    #: the field holding the kernel-gradient correction matrix (None: no corrector enabled)
    corrector: str | None = None
    #: a sub-plan's restriction (e.g. "the solid bodies"), shown instead of each term's own
    within: str | None = None
    #: how the names of the terms' ``on`` / ``between`` resolved over a run's bodies, a line
    #: per term (``hydrosph.runs.selection.Selection.explain``; set by the simulation)
    names: tuple[str, ...] = ()

    @property
    def terms(self) -> tuple[ActiveTerm, ...]:
        return tuple(t for p in self.passes for t in p.terms)

    @property
    def term_names(self) -> list[str]:
        return [t.name for t in self.terms]

    @property
    def use_kgc(self) -> bool:
        return self.corrector is not None

    def produced(self) -> set[str]:
        """Every field a term of the plan writes or adds into."""
        return {f for t in self.terms for f in (*t.cls.writes, *t.cls.accumulates)}

    def gradient_of(self, t: ActiveTerm) -> str:
        """The kernel gradient a pair term gets: plain, corrected or symmetric."""
        if not self.use_kgc or t.stage == "correction" or STAGE_KIND[t.stage] != "pair":
            return "plain"
        choice = getattr(t.params, "gradient", "default")
        return t.cls.gradient if choice == "default" else choice

    def evaluated_once(self, t: ActiveTerm) -> bool:
        """A half-pair pass calls this pair term once per pair: it declares its symmetry and
        its gradient keeps it (plain, or the symmetric corrected one); otherwise it is called
        from both sides of the pair (or, declared "gather", from row i's side only)."""
        return (t.cls.pair_symmetry in ("symmetric", "antisymmetric")
                and self.gradient_of(t) in ("plain", "symmetric"))

    def explain(self, integrated: list[tuple[str, str]] | None = None,
                pairs: str | None = None) -> str:
        """The plan in words; ``pairs`` (the config's ``neighbours.pairs``) adds how each pair
        term is evaluated."""
        lines = [f"Plan: {len(self.terms)} terms in {len(self.passes)} passes "
                 f"({sum(p.kind == 'pair' for p in self.passes)} over the neighbour list)"]
        if pairs == "half":
            lines.append("  pairs: each pair once (neighbours.pairs: half); a term is called "
                         "once per pair where it declares a symmetry its gradient keeps, else "
                         "from both sides")
        elif pairs == "gather":
            lines.append("  pairs: each particle from its own neighbours, every pair twice "
                         "(neighbours.pairs: gather)")
        if self.use_kgc:
            lines.append(f"  kernel gradient: KGC-corrected (Eq 15-16, matrix "
                         f"'{self.corrector}') for terms that use it")
        else:
            lines.append("  kernel gradient: plain (no corrector enabled)")
        enabled = set(self.term_names)
        for k, p in enumerate(self.passes, 1):
            lines.append(f"  {k}. {p.stage} [{p.kind} pass]")
            for t in p.terms:
                eq = f" ({t.cls.equations})" if t.cls.equations else ""
                via = f" [with {t.config_key}]" if t.config_key != t.name else ""
                lines.append(f"     - {t.name}{eq}{via}: " + "; ".join(
                    self._describe(t, p.kind, enabled, pairs)))
        if self.names:
            lines.append("  names in on/between (body, material or phase; say which with "
                         "body:, material:, phase:):")
            lines.extend(f"     - {line}" for line in self.names)
        if integrated:
            lines.append("  integrated: " + ", ".join(f"{s} <- {r}" for s, r in integrated))
        return "\n".join(lines)

    def _describe(self, t: ActiveTerm, kind: str, enabled: set[str],
                  pairs: str | None = None) -> list[str]:
        c = t.cls
        bits = [f"{verb} " + ", ".join(names) + tail for verb, names, tail in (
            ("reads", c.reads, ""), ("writes", c.writes, ""),
            ("overrides", c.overrides, " on its particles"), ("adds to", c.accumulates, ""),
            ("bounds", c.constrains, " after each step")) if names]
        if c.reads_params:
            bits.append("follows the parameters of " + ", ".join(
                n + ("" if n in enabled else " (not enabled)") for n in c.reads_params))
        if kind == "pair" and self.gradient_of(t) != "plain":
            bits.append(f"{self.gradient_of(t)} gradient")
        if kind == "pair" and pairs == "half":
            bits.append(f"once per pair ({c.pair_symmetry})" if self.evaluated_once(t) else
                        "from row i's side only (gather)" if c.pair_symmetry == "gather" else
                        "from both sides of each pair" + (
                            f" (the {self.gradient_of(t)} gradient breaks its symmetry)"
                            if c.pair_symmetry != "mirror" else ""))
        if self.within:
            bits.append(f"on {self.within}" + (" and the pairs between them" if kind == "pair"
                                               else ""))
            return bits
        on = t.params.on or c.default_on
        if on:
            bits.append("on " + ", ".join(on))
        between = t.params.between or c.default_between
        if kind == "pair" and between:
            bits.append("only between " + ", ".join("-".join(s) for s in between))
        return bits


def build_plan(selected: dict[str, TermParams], registry: Registry) -> Plan:
    """Compose a plan from ``{term_name: params}`` (disabled terms are skipped)."""
    active = _activate(selected, registry)
    provided = _check_requirements(active, registry)
    owner = _check_owners(active)
    _check_overrides(active, owner)
    edges = _check_reads(active, registry)
    passes = tuple(_order(active, edges))
    return Plan(passes, provided, registry.fields, _corrector(active))


def _activate(selected: dict[str, TermParams], registry: Registry) -> list[ActiveTerm]:
    """The enabled terms and their companions, in the order of ``selected``."""
    active: list[ActiveTerm] = []
    for key, params in selected.items():
        if key not in registry.terms:
            raise PlanError(f"terms.{key}: no such term; registered terms: "
                            f"{', '.join(sorted(registry.terms))}")
        if not params.enabled:
            continue
        cls = registry.terms[key].obj
        active.append(ActiveTerm(cls, params, key))
        active.extend(ActiveTerm(comp, params, key) for comp in cls.companions)
    return active


def _check_requirements(active: list[ActiveTerm], registry: Registry) -> frozenset[str]:
    """Every ``requires`` is in some enabled term's ``provides``."""
    provided = frozenset(p for t in active for p in t.cls.provides)
    for t in active:
        for req in t.cls.requires:
            if req not in provided:
                can = [e.name for e in registry.terms.values() if req in e.obj.provides]
                raise PlanError(
                    f"term '{t.name}' requires '{req}', which no enabled term provides; "
                    + (f"enable terms.{can[0]}" if can else "no registered term provides it")
                    + f" or disable terms.{t.config_key}")
    return provided


def _check_owners(active: list[ActiveTerm]) -> dict[str, ActiveTerm]:
    """A derived field has exactly one writer; returns field -> owner."""
    owner: dict[str, ActiveTerm] = {}
    for t in active:
        for fname in t.cls.writes:
            if fname in owner:
                raise PlanError(
                    f"field '{fname}' is written by two terms: {_enabled_by(owner[fname])} and "
                    f"{_enabled_by(t)}; a derived field has one owner - disable one of them, or "
                    f"make the field an accumulator")
            owner[fname] = t
    return owner


def _enabled_by(t: ActiveTerm) -> str:
    """'name', or 'name' (with terms.key) for a companion that another term's key enabled."""
    return f"'{t.name}'" if t.config_key == t.name else f"'{t.name}' (with terms.{t.config_key})"


def _check_overrides(active: list[ActiveTerm], owner: dict[str, ActiveTerm]) -> None:
    """An override runs after its field's owner, and nobody reads the field in between."""
    for o in active:
        for fname in o.cls.overrides:
            if fname not in owner:
                raise PlanError(
                    f"term '{o.name}' overrides field '{fname}' on its particles, but no enabled "
                    f"term writes it; enable its owner or disable terms.{o.config_key}")
            first = STAGE_ORDER[owner[fname].stage]
            if first >= STAGE_ORDER[o.stage]:
                raise PlanError(
                    f"term '{o.name}' (stage {o.stage}) overrides field '{fname}', whose owner "
                    f"'{owner[fname].name}' runs in stage {owner[fname].stage}; an override must "
                    f"run in a later stage")
            for t in active:
                if t is not o and fname in t.cls.reads and (
                        first < STAGE_ORDER[t.stage] <= STAGE_ORDER[o.stage]):
                    raise PlanError(
                        f"term '{t.name}' (stage {t.stage}) reads field '{fname}' between its "
                        f"owner '{owner[fname].name}' and the override by '{o.name}' (stage "
                        f"{o.stage}); it would see a half-updated field - move it after "
                        f"stage {o.stage}")


def _check_reads(active: list[ActiveTerm], registry: Registry) -> dict[str, set[str]]:
    """Every non-state field a term reads has an enabled producer in an earlier stage (or
    earlier in the same particle stage). Returns the producer -> readers edges."""
    producers: dict[str, list[ActiveTerm]] = {}
    for t in active:
        for fname in (*t.cls.writes, *t.cls.accumulates):
            producers.setdefault(fname, []).append(t)
    edges: dict[str, set[str]] = {t.name: set() for t in active}
    for t in active:
        for fname in t.cls.reads:
            if registry.fields[fname].role == "state":
                continue
            prods = [p for p in producers.get(fname, []) if p.name != t.name]
            if not prods:
                raise PlanError(_no_producer(t, fname, registry))
            for p in prods:
                if _same_stage_dependency(p, t, fname):
                    edges[p.name].add(t.name)
    return edges


def _no_producer(t: ActiveTerm, fname: str, registry: Registry) -> str:
    spec = registry.fields[fname]
    can = sorted({e.name for e in registry.terms.values()
                  if any(fname in (*c.writes, *c.accumulates) for c in (e.obj, *e.obj.companions))})
    hint = f"enable one of: {', '.join(can)}" if can else "no registered term produces it"
    return (f"term '{t.name}' reads field '{fname}' ({spec.long_name} [{spec.units}]), but no "
            f"enabled term writes it; {hint}, or disable terms.{t.config_key}")


def _same_stage_dependency(p: ActiveTerm, t: ActiveTerm, fname: str) -> bool:
    """Check producer ``p`` against reader ``t``; True when ``p`` must run first in the same
    particle stage."""
    ps, ts = STAGE_ORDER[p.stage], STAGE_ORDER[t.stage]
    if ps > ts:
        raise PlanError(f"term '{t.name}' (stage {t.stage}) reads field '{fname}', which term "
                        f"'{p.name}' produces later (stage {p.stage}); move one of them")
    if ps == ts and STAGE_KIND[t.stage] == "pair":
        raise PlanError(
            f"term '{t.name}' reads field '{fname}', produced by '{p.name}' in the same pair "
            f"stage '{t.stage}' (one pass over the neighbours); move '{t.name}' to a later stage")
    return ps == ts


def _order(active: list[ActiveTerm], edges: dict[str, set[str]]) -> list[Pass]:
    """One pass per non-empty stage; particle stages in dependency order."""
    passes = []
    for stage, kind in STAGES:
        here = [t for t in active if t.stage == stage]
        if here:
            passes.append(Pass(stage, kind, tuple(
                _toposort(here, edges) if kind == "particle" else here)))
    return passes


def _toposort(terms: list[ActiveTerm], edges: dict[str, set[str]]) -> list[ActiveTerm]:
    """Producers before readers; ties keep the order of ``terms`` (stable sums)."""
    index = {t.name: k for k, t in enumerate(terms)}
    graph = graphlib.TopologicalSorter()
    for t in terms:
        graph.add(t.name, *[p for p, readers in edges.items() if t.name in readers and p in index])
    try:
        graph.prepare()
    except graphlib.CycleError as exc:
        cycle = exc.args[1]
        raise PlanError("Cycle detected between terms: " + " -> ".join(cycle)
                        + "; each reads a field another one writes - move one to another "
                          "stage or drop one of the reads") from None
    order: list[str] = []
    while graph.is_active():
        ready = sorted(graph.get_ready(), key=index.get)
        order.extend(ready)
        graph.done(*ready)
    return [terms[index[n]] for n in order]


def _corrector(active: list[ActiveTerm]) -> str | None:
    """The field of the (single) enabled kernel-gradient corrector."""
    correctors = [t for t in active if t.cls.gradient_correction]
    if len(correctors) > 1:
        raise PlanError("two kernel-gradient correctors are enabled: " + ", ".join(
            f"'{t.name}'" for t in correctors) + "; enable one of them")
    return correctors[0].cls.gradient_correction if correctors else None
