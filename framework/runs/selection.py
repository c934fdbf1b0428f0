"""Selections: which particles (rows) and which neighbour pairs a term acts on.

A term's ``on`` / ``between`` (or, when the config gives none, its ``default_on`` /
``default_between``) name bodies, materials or phases. They become small ``uint8`` masks over
body indices: a row mask ``[group]`` and a pair mask ``[group_i, group_j]`` that the generated
drivers test; ``None`` means everything (no mask, no branch in the loop).
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError
from ..fields import PHASES


class Selection:
    """Name resolution over the bodies of one run."""

    def __init__(self, body_names: list[str], material_names: list[str],
                 phase_names: list[str], materials: list[str]):
        self.body_names = body_names          # per body
        self.material_names = material_names  # per body
        self.phase_names = phase_names        # per body
        self.materials = materials            # every material of the config

    def groups(self, name: str, where: str, default: bool = False) -> list[int]:
        """Body indices of a body, material or phase name (a phase may match no body).

        A term's own defaults (``default``) name phases, also when a body or material happens
        to be called "solid" or "fluid"."""
        groups = [] if default and name in PHASES else [
            g for g, (b, m) in enumerate(zip(self.body_names, self.material_names))
            if name in (b, m)]
        if not groups:
            groups = [g for g, ph in enumerate(self.phase_names) if ph == name]
        if not groups and name not in PHASES:
            raise ConfigError(f"{where}: unknown body, material or phase '{name}'; bodies: "
                              f"{', '.join(self.body_names)}; materials: "
                              f"{', '.join(self.materials)}; phases: {', '.join(PHASES)}")
        return groups

    def rows(self, names, where: str, default: bool = False):
        """Row mask over bodies, or None for all of them."""
        if not names:
            return None
        m = np.zeros(len(self.body_names), dtype=np.uint8)
        for name in names:
            m[self.groups(name, where, default)] = 1
        return None if m.all() else m  # all particles: no mask, no branch in the loop

    def pairs(self, between, where: str, default: bool):
        """Symmetric pair mask over bodies, or None for all pairs."""
        if not between:
            return None
        G = len(self.body_names)
        m = np.zeros((G, G), dtype=np.uint8)
        for a, b in between:
            for ga in self.groups(a, where, default):
                for gb in self.groups(b, where, default):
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
            sel = sorted({n for pair in t.params.between for n in pair})
        if sel is None:
            return self.rows(t.cls.default_on, f"{key}.on", default=True)
        return self.rows(sel, f"{key}.on")
