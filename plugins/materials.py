"""Material models. A material turns its YAML parameters into per-particle properties.

elastic_solid: rho0, K (or c0) and G; c0 = sqrt(K / rho0) (Eq 8). Or, instead of K and G,
Young's modulus E and Poisson's ratio nu: K = E / (3 (1 - 2 nu)) (the 3D bulk modulus, which
the code's c0 and EOS use), G = E / (2 (1 + nu)). Deviatoric stress follows Hooke's law with
the Jaumann rate (term ``jaumann``, Eq 5-7), using the field ``G``.
fluid: rho0, zeta (or c0) and the dynamic viscosity mu; c0 = sqrt(zeta / rho0) (Eq 8); G = 0.
wall: rigid, fixed particles of a tank or obstacle (CD-SBT); rho0 and c0 of the fluid they hold
(the wall pressure comes from the fluid, term ``wall_pressure``); they have no rates at all.

Each material declares its ``phase`` (fluid, solid or wall): terms and configs can select
particles by phase (``between: [[fluid, solid]]``).
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field, model_validator

from hydrosph.fields import FieldSpec
from hydrosph.kinds import Material
from hydrosph.params import Params, field_error
from hydrosph.pluginmanager import hookimpl


class _WeaklyCompressible(Params):
    """rho0 and either a modulus (named by ``_modulus``) or c0; c0 = sqrt(modulus / rho0) (Eq 8)."""

    _modulus = ""

    density: float = Field(gt=0, le=1e5, description="reference density rho0 [kg m-3]")
    sound_speed: float | None = Field(None, gt=0, le=1e5,
                                      description="sound speed c0 [m s-1] (instead of the modulus)")

    @model_validator(mode="after")
    def _one_of(self):
        if (getattr(self, self._modulus) is None) == (self.sound_speed is None):
            raise ValueError(f"give exactly one of {self._modulus} [Pa] or sound_speed [m s-1]")
        return self

    @property
    def c0(self) -> float:
        if self.sound_speed is not None:
            return self.sound_speed
        return math.sqrt(getattr(self, self._modulus) / self.density)


#: the two ways of giving an elastic solid's constants (the first pair also takes sound_speed
#: for bulk_modulus)
_KG, _ENU = ("bulk_modulus", "sound_speed", "shear_modulus"), ("youngs_modulus", "poisson_ratio")
_PAIRS = ("give either bulk_modulus [Pa] (or sound_speed [m s-1]) and shear_modulus [Pa], or "
          "youngs_modulus [Pa] and poisson_ratio [1]")


class ElasticSolidParams(_WeaklyCompressible):
    """rho0 and the elastic constants: K (or c0) and G, or E and nu."""

    _modulus = "bulk_modulus"

    type: Literal["elastic_solid"] = "elastic_solid"
    shear_modulus: float | None = Field(
        None, ge=0, le=1e13, description="shear modulus G [Pa], with bulk_modulus or sound_speed "
        "(or give youngs_modulus and poisson_ratio instead of both)")
    bulk_modulus: float | None = Field(None, gt=0, le=1e13,
                                       description="bulk modulus K [Pa] (3D); c0 = sqrt(K/rho0)")
    youngs_modulus: float | None = Field(
        None, gt=0, le=1e13, description="Young's modulus E [Pa], with poisson_ratio, instead of "
        "bulk_modulus and shear_modulus: K = E / (3 (1 - 2 nu)), G = E / (2 (1 + nu))")
    poisson_ratio: float | None = Field(
        None, gt=-1.0, lt=0.5, description="Poisson's ratio nu [1], with youngs_modulus; "
        "-1 < nu < 0.5 (at 0.5 the solid is incompressible: K infinite)")

    @model_validator(mode="before")
    @classmethod
    def _poisson_range(cls, data):
        nu = data.get("poisson_ratio") if isinstance(data, dict) else None
        if isinstance(nu, (int, float)) and not isinstance(nu, bool) and not -1.0 < nu < 0.5:
            high = nu >= 0.5
            why = ("at nu = 0.5 the solid is incompressible: its bulk modulus K = E / (3 (1 - 2 "
                   "nu)) is infinite, and so would be its sound speed; above 0.5 K is negative"
                   if high else "at nu = -1 the shear modulus G = E / (2 (1 + nu)) is infinite, "
                   "below -1 it is negative")
            fix = ("a nu below 0.5, e.g. 0.49 for a nearly incompressible rubber" if high else
                   "a nu above -1")
            raise field_error("poisson_ratio", f"{nu:g} is outside -1 < nu < 0.5 ({why}); "
                              f"give {fix}")
        return data

    @model_validator(mode="after")
    def _one_of(self):
        given = [k for k in (*_KG, *_ENU) if getattr(self, k) is not None]
        if any(k in given for k in _ENU):
            mixed = [k for k in given if k in _KG]
            if mixed:
                own = [k for k in given if k in _ENU]
                raise ValueError(f"{' and '.join(own)} given with {' and '.join(mixed)}: that "
                                 f"mixes the two ways of giving the elastic constants; "
                                 f"{_PAIRS}, not both (drop {' and '.join(mixed)}, or drop "
                                 f"{' and '.join(own)})")
            if len(given) < 2:
                missing = next(k for k in _ENU if k not in given)
                raise ValueError(f"{given[0]} needs {missing} too; {_PAIRS}")
            return self
        if not given:
            raise ValueError(f"no elastic constants; {_PAIRS}")
        if (self.bulk_modulus is None) == (self.sound_speed is None):
            raise ValueError("give exactly one of bulk_modulus [Pa] or sound_speed [m s-1]"
                             + ("" if self.shear_modulus is not None else f"; {_PAIRS}"))
        if self.shear_modulus is None:
            raise field_error("shear_modulus", f"required with {given[0]}; {_PAIRS}")
        return self

    @property
    def bulk(self) -> float | None:
        """K [Pa]: bulk_modulus, or E / (3 (1 - 2 nu)); None when sound_speed gives c0."""
        if self.youngs_modulus is not None:
            return self.youngs_modulus / (3.0 * (1.0 - 2.0 * self.poisson_ratio))
        return self.bulk_modulus

    @property
    def shear(self) -> float:
        """G [Pa]: shear_modulus, or E / (2 (1 + nu))."""
        if self.youngs_modulus is not None:
            return self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))
        return self.shear_modulus

    @property
    def c0(self) -> float:
        if self.youngs_modulus is not None:
            return math.sqrt(self.bulk / self.density)
        return super().c0


class ElasticSolid(Material):
    """Linear elastic solid (Eq 5-8)."""

    type = "elastic_solid"
    phase = "solid"
    Params = ElasticSolidParams
    fields = (FieldSpec("G", "Pa", "shear modulus of the material", role="state"),)

    @staticmethod
    def properties(params: ElasticSolidParams) -> dict[str, float]:
        return {"rho0": params.density, "c0": params.c0, "G": params.shear}

    @staticmethod
    def signal_speed(params: ElasticSolidParams) -> float:
        """The P-wave speed sqrt(c0^2 + 4G / (3 rho0)) [m s-1] (1.74 c0 for the elastic plate):
        the fastest wave of the solid, which sets its CFL limit."""
        c0 = params.c0
        return math.sqrt(c0 * c0 + 4.0 * params.shear / (3.0 * params.density))


class _CompressibilityParams(_WeaklyCompressible):
    """rho0 and the compressibility modulus zeta of a fluid (or c0)."""

    _modulus = "compressibility_modulus"

    compressibility_modulus: float | None = Field(
        None, gt=0, le=1e13, description="compressibility modulus zeta [Pa]; c0 = sqrt(zeta/rho0)")


class FluidParams(_CompressibilityParams):
    type: Literal["fluid"] = "fluid"
    viscosity: float = Field(1.0e-3, ge=0, le=1e6, description="dynamic viscosity mu [Pa s]")


class Fluid(Material):
    """Weakly-compressible Newtonian fluid, e.g. water (Eq 4, 8)."""

    type = "fluid"
    phase = "fluid"
    Params = FluidParams
    fields = (FieldSpec("mu", "Pa s", "dynamic viscosity of the material", role="state"),)

    @staticmethod
    def properties(params: FluidParams) -> dict[str, float]:
        return {"rho0": params.density, "c0": params.c0, "G": 0.0, "mu": params.viscosity}


class WallParams(_CompressibilityParams):
    """rho0 and zeta (or c0) of the fluid a wall holds: c0 sets the repulsion's c."""

    type: Literal["wall"] = "wall"


class Wall(Material):
    """Rigid wall particles (CD-SBT): fixed, pressure from the neighbouring fluid."""

    type = "wall"
    phase = "wall"
    Params = WallParams

    @staticmethod
    def properties(params: WallParams) -> dict[str, float]:
        return {"rho0": params.density, "c0": params.c0, "G": 0.0}


@hookimpl
def hydrosph_register_materials(registry):
    registry.add_material(ElasticSolid)
    registry.add_material(Fluid)
    registry.add_material(Wall)
