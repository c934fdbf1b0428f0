"""Builds an immutable plan from the enabled terms' declarations.

The order is derived, never hand-written: the fixed stages run in order (see
:data:`hydrosph.terms.STAGES`); inside a particle stage terms are sorted so that every producer
runs before its readers; all terms of a pair stage share one pass over the neighbours. The
scheduler refuses to build a plan - naming the term and the field - when a read field has no
producer, a producer runs too late, two terms own one field, a requirement is not provided, or a
cycle exists.
"""

from __future__ import annotations

from dataclasses import dataclass

from .errors import PlanError
from .registry import Registry
from .terms import STAGE_KIND, STAGE_ORDER, STAGES, Term, TermParams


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

    @property
    def terms(self) -> tuple[ActiveTerm, ...]:
        return tuple(t for p in self.passes for t in p.terms)

    @property
    def term_names(self) -> list[str]:
        return [t.name for t in self.terms]

    @property
    def use_kgc(self) -> bool:
        return "corrected_gradient" in self.provided

    def gradient_of(self, t: ActiveTerm) -> str:
        """The kernel gradient a pair term gets: plain, corrected or symmetric."""
        if not self.use_kgc or t.stage == "correction" or STAGE_KIND[t.stage] != "pair":
            return "plain"
        choice = getattr(t.params, "gradient", "default")
        return t.cls.gradient if choice == "default" else choice

    def explain(self, integrated: list[tuple[str, str]] | None = None) -> str:
        lines = [f"Plan: {len(self.terms)} terms in {len(self.passes)} passes "
                 f"({sum(p.kind == 'pair' for p in self.passes)} over the neighbour list)"]
        if self.use_kgc:
            lines.append("  kernel gradient: KGC-corrected (Eq 15-16) for terms that use it")
        else:
            lines.append("  kernel gradient: plain (no corrector enabled)")
        for k, p in enumerate(self.passes, 1):
            lines.append(f"  {k}. {p.stage} [{p.kind} pass]")
            for t in p.terms:
                bits = []
                if t.cls.reads:
                    bits.append("reads " + ", ".join(t.cls.reads))
                if t.cls.writes:
                    bits.append("writes " + ", ".join(t.cls.writes))
                if t.cls.overrides:
                    bits.append("overrides " + ", ".join(t.cls.overrides) + " on its particles")
                if t.cls.accumulates:
                    bits.append("adds to " + ", ".join(t.cls.accumulates))
                if t.cls.constrains:
                    bits.append("bounds " + ", ".join(t.cls.constrains) + " after each step")
                if p.kind == "pair" and self.gradient_of(t) != "plain":
                    bits.append(f"{self.gradient_of(t)} gradient")
                on = t.params.on or t.cls.default_on
                if on:
                    bits.append("on " + ", ".join(on))
                between = t.params.between or t.cls.default_between
                if p.kind == "pair" and between:
                    bits.append("only between " + ", ".join("-".join(s) for s in between))
                eq = f" ({t.cls.equations})" if t.cls.equations else ""
                via = f" [with {t.config_key}]" if t.config_key != t.name else ""
                lines.append(f"     - {t.name}{eq}{via}: " + "; ".join(bits))
        if integrated:
            lines.append("  integrated: " + ", ".join(f"{s} <- {r}" for s, r in integrated))
        return "\n".join(lines)


def build_plan(selected: dict[str, TermParams], registry: Registry) -> Plan:
    """Compose a plan from ``{term_name: params}`` (disabled terms are skipped)."""
    active: list[ActiveTerm] = []
    for key, params in selected.items():
        if key not in registry.terms:
            raise PlanError(f"terms.{key}: no such term; registered terms: "
                            f"{', '.join(sorted(registry.terms))}")
        if not params.enabled:
            continue
        cls = registry.terms[key].obj
        active.append(ActiveTerm(cls, params, key))
        for comp in cls.companions:
            active.append(ActiveTerm(comp, params, key))

    provided = frozenset(p for t in active for p in t.cls.provides)
    for t in active:
        for req in t.cls.requires:
            if req not in provided:
                can = [e.name for e in registry.terms.values() if req in e.obj.provides]
                raise PlanError(
                    f"term '{t.name}' requires '{req}', which no enabled term provides; "
                    + (f"enable terms.{can[0]}" if can else "no registered term provides it")
                    + f" or disable terms.{t.config_key}"
                )

    owner: dict[str, ActiveTerm] = {}
    for t in active:
        for fname in t.cls.writes:
            if fname in owner:
                raise PlanError(
                    f"field '{fname}' is written by two terms: '{owner[fname].name}' and "
                    f"'{t.name}'; a derived field has one owner - disable one of them, or make "
                    f"the field an accumulator"
                )
            owner[fname] = t
    overridden: dict[str, list[ActiveTerm]] = {}
    for t in active:
        for fname in t.cls.overrides:
            if fname not in owner:
                raise PlanError(
                    f"term '{t.name}' overrides field '{fname}' on its particles, but no enabled "
                    f"term writes it; enable its owner or disable terms.{t.config_key}")
            if STAGE_ORDER[owner[fname].stage] >= STAGE_ORDER[t.stage]:
                raise PlanError(
                    f"term '{t.name}' (stage {t.stage}) overrides field '{fname}', whose owner "
                    f"'{owner[fname].name}' runs in stage {owner[fname].stage}; an override must "
                    f"run in a later stage")
            overridden.setdefault(fname, []).append(t)
    for fname, terms in overridden.items():
        first = STAGE_ORDER[owner[fname].stage]
        for o in terms:
            for t in active:
                if t is o or fname not in t.cls.reads:
                    continue
                if first < STAGE_ORDER[t.stage] <= STAGE_ORDER[o.stage]:
                    raise PlanError(
                        f"term '{t.name}' (stage {t.stage}) reads field '{fname}' between its "
                        f"owner '{owner[fname].name}' and the override by '{o.name}' (stage "
                        f"{o.stage}); it would see a half-updated field - move it after "
                        f"stage {o.stage}")
    producers: dict[str, list[ActiveTerm]] = {}
    for t in active:
        for fname in (*t.cls.writes, *t.cls.accumulates):
            producers.setdefault(fname, []).append(t)

    edges: dict[str, set[str]] = {t.name: set() for t in active}  # producer -> readers
    for t in active:
        reads = list(t.cls.reads)
        for fname in reads:
            spec = registry.fields[fname]
            if spec.role == "state":
                continue
            prods = [p for p in producers.get(fname, []) if p.name != t.name]
            if not prods:
                can = sorted({e.name for e in registry.terms.values()
                              if fname in (*e.obj.writes, *e.obj.accumulates)
                              or any(fname in (*c.writes, *c.accumulates) for c in e.obj.companions)})
                hint = f"enable one of: {', '.join(can)}" if can else "no registered term produces it"
                raise PlanError(
                    f"term '{t.name}' reads field '{fname}' ({spec.long_name} [{spec.units}]), "
                    f"but no enabled term writes it; {hint}, or disable terms.{t.config_key}"
                )
            for p in prods:
                ps, ts = STAGE_ORDER[p.stage], STAGE_ORDER[t.stage]
                if ps > ts:
                    raise PlanError(
                        f"term '{t.name}' (stage {t.stage}) reads field '{fname}', which term "
                        f"'{p.name}' produces later (stage {p.stage}); move one of them"
                    )
                if ps == ts:
                    if STAGE_KIND[t.stage] == "pair":
                        raise PlanError(
                            f"term '{t.name}' reads field '{fname}', produced by '{p.name}' in the "
                            f"same pair stage '{t.stage}' (one pass over the neighbours); move "
                            f"'{t.name}' to a later stage"
                        )
                    edges[p.name].add(t.name)

    passes = []
    for stage, kind in STAGES:
        here = [t for t in active if t.stage == stage]
        if not here:
            continue
        if kind == "particle":
            here = _toposort(here, edges)
        passes.append(Pass(stage, kind, tuple(here)))
    return Plan(tuple(passes), provided, registry.fields)


def _toposort(terms: list[ActiveTerm], edges: dict[str, set[str]]) -> list[ActiveTerm]:
    by_name = {t.name: t for t in terms}
    indeg = {t.name: 0 for t in terms}
    for a in by_name:
        for b in edges[a]:
            if b in indeg:
                indeg[b] += 1
    order: list[ActiveTerm] = []
    ready = [t.name for t in terms if indeg[t.name] == 0]  # ties: term name order (stable sums)
    while ready:
        a = ready.pop(0)
        order.append(by_name[a])
        for b in sorted(edges[a]):
            if b in indeg:
                indeg[b] -= 1
                if indeg[b] == 0:
                    ready.append(b)
    if len(order) != len(terms):
        left = [n for n, d in indeg.items() if d > 0]
        raise PlanError("Cycle detected between terms: " + " -> ".join(left + left[:1]))
    return order
