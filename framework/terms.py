"""The term contract: what a physics plugin declares so the scheduler can compose it.

A term is a class. It declares *what* it does (reads, writes, accumulates, requires) and
supplies one small jitted function; the framework owns every loop. See docs/plugin-author.md.

Pair terms (stages ``correction`` and ``interaction``) supply::

    @staticmethod
    @numba.njit(inline="always")
    def pair(i, j, xij, yij, r, w, gx, gy, f, c):
        # i, j: particle indices; xij = x_i - x_j; r = |x_ij|; w = W(r, h);
        # (gx, gy) = grad_i W_ij (KGC-corrected when the plan has a corrector and the term's
        # ``gradient`` is "corrected"); f: namedtuple of all field arrays; c: the term's constants.
        return (contribution_0, contribution_1, ...)

The returned floats are, in order, the components of ``writes``, ``overrides``, then
``accumulates``. Sums over
neighbours j go to row i only (gather form: race-free and deterministic). A pair term that
``writes`` a field may post-process its sums with ``finish(i, sums, f, c) -> tuple``.

Particle terms (stages ``state``, ``constitutive``, ``external``) supply
``particle(i, f, c) -> tuple`` and may read row i of any available field.

Constraint terms (stage ``constraint``) run once after every time step, not in the evaluation
of the rates: ``particle(i, f, c)`` returns new values of the *state* fields listed in
``constrains`` (e.g. a lower bound on the density), stored on the term's particles only.
They read state fields only (derived fields belong to the last evaluation).
"""

from __future__ import annotations

from typing import Any, ClassVar, Literal

from pydantic import Field

from .errors import PluginError
from .fields import FieldSpec
from .params import Params

#: The fixed stages of one evaluation of the rates, in execution order, with their loop kind.
#: Terms of one pair stage share a single pass over the neighbour list.
STAGES: tuple[tuple[str, str], ...] = (
    ("correction", "pair"),      # kernel corrections (KGC matrix) from positions only
    ("state", "particle"),       # equations of state, stress-derived per-particle quantities
    ("boundary", "pair"),        # boundary (wall) values from the state, gradients others read
    ("interaction", "pair"),     # every pairwise sum: continuity, momentum, gradients, repulsion
    ("constitutive", "particle"),  # rates from gradients (Jaumann stress rate)
    ("external", "particle"),    # body forces (gravity), per-particle sources
    ("constraint", "particle"),  # after each time step: bounds on the new state (not a rate)
)
#: Stages run once per time step on the integrated state, outside the evaluation of the rates.
AFTER_STEP = ("constraint",)
#: Stages re-run on the stored state before each output frame, so that the derived fields
#: written (pressure, ...) belong to it: their terms may write derived fields, never accumulate.
REFRESHED = ("state", "boundary")
STAGE_KIND = dict(STAGES)
STAGE_ORDER = {name: k for k, (name, _) in enumerate(STAGES)}


#: Default particle selection of the bulk physics terms: everything that moves (walls have no
#: rates), and every pair except solid-wall (a wall's pressure is the fluid's, so a solid
#: touching a wall meets it only through the repulsion, which a config enables explicitly).
MOVING = ("fluid", "solid")
BULK_PAIRS = (("fluid", "fluid"), ("fluid", "solid"), ("fluid", "wall"), ("solid", "solid"))


class TermParams(Params):
    """Base of every term's parameter model (frozen, unknown keys rejected, strict numbers).

    ``enabled`` toggles the term; ``between`` (pair terms) / ``on`` (particle terms) restrict it
    to bodies or materials by name.
    """

    enabled: bool = Field(True, description="include this term in the plan")
    between: list[tuple[str, str]] | None = Field(
        None,
        description="pair terms only: act only between these (body, material or phase) name "
        "pairs, in both orders (body:NAME, material:NAME, phase:NAME say which; a name must "
        "select some particle, and must not mean two different sets); null = the term's "
        "default (usually between all particles)",
    )
    on: list[str] | None = Field(
        None,
        description="act only on (write or add to) the particles of these bodies, materials or "
        "phases (fluid, solid, wall; body:NAME, material:NAME, phase:NAME say which); null = "
        "the term's default (usually all)",
    )
    gradient: Literal["default", "plain", "corrected", "symmetric"] = Field(
        "default",
        description="pair terms only: kernel gradient used when a corrector (kgc) is enabled: "
        "'corrected' = L_i grad W_ij (Eq 15), 'symmetric' = (L_i + L_j)/2 grad W_ij "
        "(antisymmetric: conserves momentum), 'plain' = uncorrected, 'default' = the term's own",
    )


class Term:
    """Base class of force terms / correctors. Subclass :class:`PairTerm` or :class:`ParticleTerm`."""

    name: ClassVar[str] = ""
    stage: ClassVar[str] = ""
    description: ClassVar[str] = ""
    equations: ClassVar[str] = ""  # e.g. "Eq 11" of Liu, Shao & Li (2013)
    reads: ClassVar[tuple[str, ...]] = ()
    writes: ClassVar[tuple[str, ...]] = ()
    accumulates: ClassVar[tuple[str, ...]] = ()
    #: Derived fields this term rewrites on its own particles (``on``) after their owner, in a
    #: later stage (a boundary condition: the wall term sets ``p`` on wall particles).
    overrides: ClassVar[tuple[str, ...]] = ()
    #: State fields a ``constraint``-stage term rewrites on its particles after each time step.
    constrains: ClassVar[tuple[str, ...]] = ()
    #: Default ``on`` / ``between`` when the config gives none: names of phases (fluid, solid,
    #: wall), bodies or materials. Empty = all particles / all pairs.
    default_on: ClassVar[tuple[str, ...]] = ()
    default_between: ClassVar[tuple[tuple[str, str], ...]] = ()
    requires: ClassVar[tuple[str, ...]] = ()
    provides: ClassVar[tuple[str, ...]] = ()
    #: Other terms whose parameters ``constants()`` reads through ``ctx.terms`` (e.g. the wall
    #: pressure follows gravity's g); reading an undeclared one is an error. Shown in the plan.
    reads_params: ClassVar[tuple[str, ...]] = ()
    #: A kernel-gradient corrector names the TENSOR2 field (xx, xy, yx, yy) that holds its
    #: correction matrix L_i (KGC: ``"L"``); pair terms then receive L_i grad W (Eq 15).
    gradient_correction: ClassVar[str | None] = None
    #: New fields this term introduces into the catalogue.
    fields: ClassVar[tuple[FieldSpec, ...]] = ()
    #: Terms enabled together with this one, sharing its params (not configurable on their own).
    companions: ClassVar[tuple[type["Term"], ...]] = ()
    Params: ClassVar[type[TermParams]] = TermParams

    # --- constants handed to the jitted body --------------------------------------------
    @classmethod
    def constants(cls, params: TermParams, ctx: "PlanContext") -> dict[str, float]:
        """Numbers the jitted body needs, as a name -> float mapping.

        The default passes every numeric parameter. Override to add derived values (e.g. W(dx)).
        They reach the body as a namedtuple ``c`` (``c.alpha``) at run time, so changing a value
        never recompiles (the names are part of the generated code, the values are not).
        """
        out = {}
        for key, value in params.model_dump().items():
            if key in ("enabled",):
                continue
            if isinstance(value, bool):
                out[key] = float(value)
            elif isinstance(value, (int, float)):
                out[key] = float(value)
        return out

    @classmethod
    def initial_state(cls, params: TermParams, init) -> None:
        """Adjust the initial state once at set-up, before the particle masses are computed
        (gravity: the hydrostatic density of bodies with a free surface). ``init`` is a
        :class:`hydrosph.runs.bodies.InitialState`. The default does nothing."""

    @classmethod
    def kind(cls) -> str:
        return STAGE_KIND[cls.stage]

    @classmethod
    def describe(cls) -> str:
        return (cls.description or (cls.__doc__ or "").strip().splitlines()[0]
                if (cls.description or cls.__doc__) else "")


class PairTerm(Term):
    """A term summed over neighbour pairs. Supply ``pair`` (and optionally ``finish``)."""

    #: Kernel gradient used when the plan has a corrector (always plain otherwise):
    #: "corrected" = L_i grad_i W_ij (Eq 15); "symmetric" = (L_i + L_j)/2 grad_i W_ij, which keeps
    #: a pair force antisymmetric (momentum-conserving); "plain" = uncorrected.
    #: Users override it per term with ``terms.<name>.gradient``.
    gradient: ClassVar[str] = "corrected"
    pair: ClassVar[Any] = None
    finish: ClassVar[Any] = None
    #: How the half-pair engine (``neighbours.pairs: half``) may evaluate the pair (i, j):
    #: "mirror" (default) = the body is called for (i, j) and for (j, i), exactly as the gather
    #: form would call it for both rows; "symmetric" / "antisymmetric" = the body's result
    #: S_ij satisfies S_ji = +S_ij / -S_ij, so it is called once and added to both rows (only
    #: with a plain or symmetric gradient; a corrected one breaks the symmetry and the term is
    #: mirrored); "gather" = always from row i's side over all its neighbours.
    pair_symmetry: ClassVar[str] = "mirror"
    #: The weight of the other particle the driver multiplies the body's result by: row i gets
    #: w_j S_ij (and, for a declared symmetry, row j gets +/- w_i S_ij). A field name ("m") or
    #: a ratio of two ("m/rho": the volume); None = the body returns the contribution itself.
    #: A term declaring a symmetry must declare its weight (the body then leaves out m_j).
    pair_weight: ClassVar[str | None] = None


class ParticleTerm(Term):
    """A term evaluated once per particle. Supply ``particle``."""

    particle: ClassVar[Any] = None



class PlanContext:
    """What a term may consult when packing constants: resolution, kernel, materials, bodies.

    ``terms`` holds the parameters of the *enabled* terms this term declared in
    ``reads_params`` (absent when that term is not enabled); reading any other raises a
    :class:`~hydrosph.errors.PluginError`. Raise :class:`~hydrosph.errors.ConfigError` from
    ``constants()`` for a combination of parameters that cannot work: it reaches the user as
    one message (exit 2), where any other exception is a plugin defect.
    """

    def __init__(self, dx: float, h: float, kernel, materials: dict, body_names: list[str],
                 terms: dict | None = None, reader: type[Term] | None = None):
        self.dx = dx
        self.h = h
        self.kernel = kernel
        self.materials = materials
        self.body_names = body_names
        self._enabled = {k: v for k, v in (terms or {}).items() if v.enabled}
        self.terms = TermParamsView(self._enabled, reader)

    def for_term(self, cls: type[Term]) -> "PlanContext":
        """The context as term ``cls`` sees it (its declared ``reads_params`` only)."""
        return PlanContext(self.dx, self.h, self.kernel, self.materials, self.body_names,
                           self._enabled, cls)


class TermParamsView:
    """Read-only mapping of enabled terms' params, limited to a term's ``reads_params``."""

    def __init__(self, enabled: dict, reader: type[Term] | None):
        self._enabled = enabled
        self._reader = reader

    def _check(self, name: str) -> None:
        if self._reader is not None and name not in self._reader.reads_params:
            raise PluginError(
                f"term '{self._reader.name}' reads the parameters of term '{name}' without "
                f"declaring it; add {name!r} to {self._reader.__name__}.reads_params")

    def get(self, name: str, default=None):
        self._check(name)
        return self._enabled.get(name, default)

    def __getitem__(self, name: str):
        self._check(name)
        return self._enabled[name]

    def __contains__(self, name: str) -> bool:
        self._check(name)
        return name in self._enabled

    def keys(self) -> list[str]:
        """The declared terms that are enabled."""
        declared = self._reader.reads_params if self._reader is not None else self._enabled
        return [n for n in declared if n in self._enabled]

    def __iter__(self):
        return iter(self.keys())

    def items(self):
        return [(n, self._enabled[n]) for n in self.keys()]
