"""Material models. A material turns its YAML parameters into per-particle properties.

elastic_solid: rho0, K (or c0) and G; c0 = sqrt(K / rho0) (Eq 8). Deviatoric stress follows
Hooke's law with the Jaumann rate (term ``jaumann``, Eq 5-7), using the field ``G``.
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
from hydrosph.params import Params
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


class ElasticSolidParams(_WeaklyCompressible):
    _modulus = "bulk_modulus"

    type: Literal["elastic_solid"] = "elastic_solid"
    shear_modulus: float = Field(ge=0, le=1e13, description="shear modulus G [Pa]")
    bulk_modulus: float | None = Field(None, gt=0, le=1e13,
                                       description="bulk modulus K [Pa]; c0 = sqrt(K/rho0)")


class ElasticSolid(Material):
    """Linear elastic solid (Eq 5-8)."""

    type = "elastic_solid"
    phase = "solid"
    Params = ElasticSolidParams
    fields = (FieldSpec("G", "Pa", "shear modulus of the material", role="state"),)

    @staticmethod
    def properties(params: ElasticSolidParams) -> dict[str, float]:
        return {"rho0": params.density, "c0": params.c0, "G": params.shear_modulus}

    @staticmethod
    def signal_speed(params: ElasticSolidParams) -> float:
        """The P-wave speed sqrt(c0^2 + 4G / (3 rho0)) [m s-1] (1.74 c0 for the elastic plate):
        the fastest wave of the solid, which sets its CFL limit."""
        c0 = params.c0
        return math.sqrt(c0 * c0 + 4.0 * params.shear_modulus / (3.0 * params.density))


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
