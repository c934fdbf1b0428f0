"""Selections: which particles (rows) and which neighbour pairs a term acts on.

A term's ``on`` / ``between`` (or, when the config gives none, its ``default_on`` /
``default_between``) name bodies, materials or phases. They become small ``uint8`` masks over
body indices: a row mask ``[group]`` and a pair mask ``[group_i, group_j]`` that the generated
drivers test; ``None`` means everything (no mask, no branch in the loop).

How a name resolves: ``body:NAME``, ``material:NAME`` and ``phase:NAME`` say which is meant. A
plain name means every body, material or phase of that name; when two of those meanings select
different particles (a material called ``solid`` beside another solid material) the name is
ambiguous and refused, and so is a name that selects no particle (a phase no body has, a
material no body uses). A term's own defaults name phases.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..errors import ConfigError
from ..fields import PHASES

#: the prefixes that say what a name of ``on`` / ``between`` is (``phase:wall``)
KINDS = ("body", "material", "phase")


class Selection:
    """Name resolution over the bodies of one run."""

    def __init__(self, body_names: list[str], material_names: list[str],
                 phase_names: list[str], materials: list[str]):
        self.body_names = body_names          # per body
        self.material_names = material_names  # per body
        self.phase_names = phase_names        # per body
        self.materials = materials            # every material of the config

    @classmethod
    def resolve(cls, plan, rows, materials: list[str]) -> tuple["Selection", object]:
        """The selection over the bodies ``rows`` (each with a ``name``, ``material`` and
        ``phase``) of a run whose config defines ``materials``, and ``plan`` with the names of
        its terms' ``on`` / ``between`` resolved for ``Plan.explain`` (:meth:`explain`)."""
        sel = cls([r.name for r in rows], [r.material for r in rows], [r.phase for r in rows],
                  list(materials))
        return sel, replace(plan, names=tuple(sel.explain(plan)))

    def meanings(self, name: str, default: bool = False) -> list[tuple[str, str, list[int]]]:
        """(kind, name, body indices) of every meaning of ``name`` that selects a particle:
        the one its prefix names, or each of body, material and phase of that name. A term's
        own defaults (``default``) name phases, also when a body or material happens to be
        called "solid" or "fluid"."""
        kind, sep, rest = name.partition(":")
        if sep and kind in KINDS:
            if kind == "phase" and rest not in PHASES:
                raise KeyError(rest)
            kinds, name = (kind,), rest
        else:
            kinds = ("phase",) if default and name in PHASES else KINDS
        out = []
        for kind in kinds:
            per = {"body": self.body_names, "material": self.material_names,
                   "phase": self.phase_names}[kind]
            groups = [g for g, n in enumerate(per) if n == name]
            if groups:
                out.append((kind, name, groups))
        return out

    def groups(self, name: str, where: str, default: bool = False, entry=None) -> list[int]:
        """Body indices of a body, material or phase name (module docstring); ``entry`` (the
        ``between`` pair it is in) is named in the errors. A default may match no body."""
        try:
            found = self.meanings(name, default)
        except KeyError:
            raise ConfigError(f"{where}: unknown phase in '{name}'{self._in(entry)}; phases: "
                              f"{', '.join(PHASES)}") from None
        if len({tuple(g) for _, _, g in found}) > 1:
            raise ConfigError(
                f"{where}: '{name}'{self._in(entry)} is ambiguous: it is "
                + " and ".join(f"{k} {n} ({self._bodies(g)})" for k, n, g in found)
                + ", which select different particles; say which: "
                + " or ".join(f"{k}:{n}" for k, n, _ in found)
                + " (or rename the body or material)")
        if found or default:
            return found[0][2] if found else []
        kind, sep, bare = name.partition(":")
        bare = bare if sep and kind in KINDS else name
        what = (f"'{name}'{self._in(entry)} selects no particle here"
                if bare in (*self.body_names, *self.materials, *PHASES) else
                f"unknown body, material or phase '{name}'{self._in(entry)}")
        raise ConfigError(
            f"{where}: {what}; bodies: {', '.join(self.body_names)}; materials: "
            f"{', '.join(self.materials)} (used by a body: "
            f"{', '.join(dict.fromkeys(self.material_names))}); phases: {', '.join(PHASES)} "
            f"(present: {', '.join(dict.fromkeys(self.phase_names))})")

    @staticmethod
    def _in(entry) -> str:
        return "" if entry is None else f" (in [{', '.join(entry)}])"

    def _bodies(self, groups) -> str:
        names = [self.body_names[g] for g in groups]
        return ("body " if len(names) == 1 else "bodies ") + ", ".join(names)

    def describe(self, name: str, default: bool = False) -> str:
        """How ``name`` resolves, for ``hydrosph plan``: ``wall = phase wall (body tank)``."""
        try:
            found = self.meanings(name, default)
        except KeyError:  # refused (with the phases there are) when the masks are made
            return f"{name} = an unknown phase"
        if not found:
            return f"{name} = nothing here"
        bodies = "" if [k for k, _, _ in found] == ["body"] else f" ({self._bodies(found[0][2])})"
        return f"{name} = " + " = ".join(f"{k} {n}" for k, n, _ in found) + bodies

    def explain(self, plan) -> list[str]:
        """How every name given to a term's ``on`` and ``between`` resolved, a line per term:
        ``repulsion between fluid-wall: fluid = phase fluid (body water), wall = ...``."""
        lines = []
        for t in plan.terms:
            if t.name != t.config_key:  # a companion follows its parent's names
                continue
            for key, value in (("on", t.params.on), ("between", t.params.between)):
                if not value:
                    continue
                names = value if key == "on" else [n for pair in value for n in pair]
                shown = ", ".join(value) if key == "on" else ", ".join("-".join(p) for p in value)
                lines.append(f"{t.name} {key} {shown}: " + ", ".join(
                    self.describe(n) for n in dict.fromkeys(names)))
        return lines

    def rows(self, names, where: str, default: bool = False, entries=None):
        """Row mask over bodies, or None for all of them; ``entries``: the ``between`` pair of
        each name (a companion acting on its parent's pairs), named in the errors."""
        if not names:
            return None
        m = np.zeros(len(self.body_names), dtype=np.uint8)
        for k, name in enumerate(names):
            m[self.groups(name, where, default, entries[k] if entries else None)] = 1
        return None if m.all() else m  # all particles: no mask, no branch in the loop

    def pairs(self, between, where: str, default: bool):
        """Symmetric pair mask over bodies, or None for all pairs."""
        if not between:
            return None
        G = len(self.body_names)
        m = np.zeros((G, G), dtype=np.uint8)
        for a, b in between:
            for ga in self.groups(a, where, default, (a, b)):
                for gb in self.groups(b, where, default, (a, b)):
                    m[ga, gb] = m[gb, ga] = 1
        return None if m.all() else m

    def of_pair_term(self, t):
        """(pair mask, row mask) of an active pair term; the term's defaults apply where the
        config gives none."""
        key = f"terms.{t.config_key}"
        if t.name == t.config_key and t.params.on is not None:
            rows = self.rows(t.params.on, f"{key}.on")
        else:
            rows = self.rows(t.cls.default_on, f"{key}.on", default=True)
        between = t.params.between
        default = between is None
        return self.pairs(t.cls.default_between if default else between,
                          f"{key}.between", default), rows

    def of_particle_term(self, t):
        """Row mask of an active particle term (a companion of a pair term acts on the bodies
        of its parent's ``between``)."""
        key = f"terms.{t.config_key}"
        own = t.name == t.config_key
        if own and t.params.between is not None:
            raise ConfigError(f"{key}.between: '{t.name}' is a particle term; use `on`")
        if own and t.params.gradient != "default":
            raise ConfigError(f"{key}.gradient: '{t.name}' is a particle term; it has no "
                              f"kernel gradient to choose")
        sel = t.params.on
        if sel is None and t.params.between is not None:  # companion of a pair term
            pairs = [tuple(pair) for pair in t.params.between]
            return self.rows([n for pair in pairs for n in pair], f"{key}.between",
                             entries=[pair for pair in pairs for _ in pair])
        if sel is None:
            return self.rows(t.cls.default_on, f"{key}.on", default=True)
        return self.rows(sel, f"{key}.on")
