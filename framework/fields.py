"""The field catalogue: every per-particle array, with its shape, units and meaning.

The particle store is allocated from this catalogue, the output writer takes units and long
names from it, and the scheduler checks every term's ``reads``/``writes``/``accumulates``
against it. Plugins add their own fields by listing :class:`FieldSpec` objects in a term's
``fields`` attribute (or a material's).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: Field roles. ``state``: integrated in time or fixed at set-up (available to every term);
#: ``derived``: written by exactly one term each evaluation; ``accumulator``: a shared sum
#: that the framework zeroes before each evaluation and any number of terms add into.
ROLES = ("state", "derived", "accumulator")


@dataclass(frozen=True)
class FieldSpec:
    """One per-particle field.

    Parameters
    ----------
    name : short physics name used in code (``rho``, ``tau``, ...).
    units : UDUNITS string (``kg m-3``), ``1`` for dimensionless.
    long_name : human description used as the netCDF ``long_name``.
    components : component labels; empty for a scalar (stored as shape ``(n,)``).
    role : one of :data:`ROLES`.
    dtype : numpy dtype name.
    rate_of : for accumulators that are time derivatives, the state field they integrate.
    output_name : name of the netCDF variable when the field is written per frame (default: the
        field name); the core fields use descriptive names (``x`` is ``position``).
    solid_stress : the field holds the deviatoric stress a solid carries (components xx, xy,
        yy; plane strain, zz = -(xx + yy)): ``tau`` of the paper's solid, a total-Lagrangian
        solid's deviatoric Cauchy stress. It is written to every frame of a run whose plan
        produces it (as the defaults are), and the von Mises stress of ``hydrosph export`` and
        ``plot`` is computed from the sum of such fields (:func:`frame_output`).
    """

    name: str
    units: str
    long_name: str
    components: tuple[str, ...] = ()
    role: str = "derived"
    dtype: str = "float64"
    rate_of: str | None = None
    output_name: str = ""
    solid_stress: bool = False

    @property
    def variable(self) -> str:
        """The netCDF variable this field is written to."""
        return self.output_name or self.name

    @property
    def ncomp(self) -> int:
        return max(1, len(self.components))

    def allocate(self, n: int) -> np.ndarray:
        shape = (n,) if not self.components else (n, len(self.components))
        return np.zeros(shape, dtype=self.dtype)


SPACE = ("x", "y")
SYM2 = ("xx", "xy", "yy")
TENSOR2 = ("xx", "xy", "yx", "yy")
#: output dimension of each standard component set (other sets: ``<field>_component``)
COMPONENT_DIMS = {SPACE: "space", SYM2: "component", TENSOR2: "tensor_component"}

#: Material phases: the codes stored in the ``phase`` field, and their names (index = code).
#: Plugins compare with the constants (``f.phase[i] == FLUID``), never with bare numbers.
FLUID, SOLID, WALL = 0, 1, 2
PHASES = ("fluid", "solid", "wall")

#: Fields written to every output frame; ``output.fields`` in the config adds more (and so does
#: a term that produces a ``solid_stress`` field: :func:`frame_output`).
DEFAULT_OUTPUT = ("x", "v", "rho", "p", "tau")

#: Fields the framework itself owns. Physics plugins add theirs (``L``, ``grad_v``, ``R``...).
CORE_FIELDS = (
    FieldSpec("x", "m", "particle position", SPACE, role="state", output_name="position"),
    FieldSpec("v", "m s-1", "particle velocity", SPACE, role="state", output_name="velocity"),
    FieldSpec("x0", "m", "initial (reference) position", SPACE, role="state"),
    FieldSpec("rho", "kg m-3", "density", role="state", output_name="density"),
    FieldSpec("tau", "Pa", "deviatoric stress tau", SYM2, role="state",
              output_name="deviatoric_stress", solid_stress=True),
    FieldSpec("m", "kg", "particle mass", role="state"),
    FieldSpec("rho0", "kg m-3", "reference density of the material", role="state"),
    FieldSpec("c0", "m s-1", "reference sound speed of the material", role="state"),
    FieldSpec("group", "1", "body index of the particle", role="state", dtype="int32"),
    FieldSpec("mat", "1", "material index of the particle (order of `materials:`)", role="state",
              dtype="int32"),
    FieldSpec("phase", "1", "material phase: FLUID (0), SOLID (1), WALL (2) of hydrosph.fields",
              role="state", dtype="int32"),
    FieldSpec("fixed", "1", "1 where the particle is clamped (not moved by the integrator)",
              role="state", dtype="int8"),
    FieldSpec("a", "m s-2", "acceleration", SPACE, role="accumulator", rate_of="v",
              output_name="acceleration"),
    FieldSpec("drho", "kg m-3 s-1", "density rate", role="accumulator", rate_of="rho",
              output_name="density_rate"),
    FieldSpec("dtau", "Pa s-1", "deviatoric stress rate", SYM2, role="accumulator", rate_of="tau",
              output_name="deviatoric_stress_rate"),
    FieldSpec("p", "Pa", "pressure", role="derived", output_name="pressure"),
    FieldSpec("v_extra", "m s-1", "extra drift velocity added to v when moving particles "
              "(e.g. XSPH)", SPACE, role="accumulator"),
)


@dataclass
class FieldCatalogue:
    """Name -> :class:`FieldSpec`; adding a different spec under an existing name is an error."""

    specs: dict[str, FieldSpec] = field(default_factory=dict)
    #: who declared each field ("hydrosph", "term 'kgc'", "material 'elastic_solid'")
    owners: dict[str, str] = field(default_factory=dict)

    def add(self, spec: FieldSpec, owner: str = "hydrosph") -> None:
        from .errors import PluginError

        if not spec.name.isidentifier() or "__" in spec.name or spec.name.startswith("_"):
            raise PluginError(f"field name {spec.name!r} declared by {owner} must be an "
                              f"identifier without double underscores")
        old = self.specs.get(spec.name)
        if old is not None and old != spec:
            raise PluginError(
                f"field '{spec.name}' declared by {owner} conflicts with an existing declaration "
                f"({old.long_name!r} [{old.units}]); use another name or the same FieldSpec"
            )
        self.specs[spec.name] = spec
        self.owners.setdefault(spec.name, owner)

    def __contains__(self, name: str) -> bool:
        return name in self.specs

    def __getitem__(self, name: str) -> FieldSpec:
        return self.specs[name]

    def names(self) -> list[str]:
        return list(self.specs)


def core_catalogue() -> FieldCatalogue:
    cat = FieldCatalogue()
    for spec in CORE_FIELDS:
        cat.add(spec)
    return cat


def frame_output(catalogue: FieldCatalogue, produced, extra=()) -> list[str]:
    """The fields written to every frame: :data:`DEFAULT_OUTPUT`, every ``solid_stress`` field
    that an enabled term produces (``produced``: ``Plan.produced()``), then ``extra`` (the
    config's ``output.fields``), each once."""
    stress = [n for n, spec in catalogue.specs.items() if spec.solid_stress and n in produced]
    return list(dict.fromkeys((*DEFAULT_OUTPUT, *stress, *extra)))
