"""Head-on collision of two rubber rings (Liu, Shao & Li 2013 section 3.1; Gray et al. 2001).

Two identical rings (inner radius 0.03 m, outer 0.04 m) with centres 0.09 m apart move toward
each other at 50 m/s each. Particles sit on a square lattice of spacing dx centred on each ring
centre, kept where inner_radius <= r < outer_radius (17,584 particles at dx = 0.5 mm, 4,408 at 1 mm).

Probes: ``A`` is the particle of the left ring on the horizontal centre line nearest the contact
side (largest x on y = 0); ``B`` its mirror image on the right ring.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from hydrosph.particles import Body, CaseGeometry, ProbeRef
from hydrosph.kinds import Case
from hydrosph.params import Params
from hydrosph.pluginmanager import hookimpl


class RubberRingsParams(Params):
    type: Literal["rubber_rings"] = "rubber_rings"
    inner_radius: float = Field(0.03, gt=0, le=10, description="inner radius of each ring [m]")
    outer_radius: float = Field(0.04, gt=0, le=10, description="outer radius of each ring [m]")
    centre_distance: float = Field(0.09, gt=0, le=100, description="distance between centres [m]")
    speed: float = Field(50.0, ge=0, le=1e4,
                         description="speed of each ring toward the other [m s-1]")
    material: str = Field("rubber", description="name of the material (under `materials:`)")

    @model_validator(mode="after")
    def _geometry(self):
        if self.inner_radius >= self.outer_radius:
            raise ValueError("inner_radius must be smaller than outer_radius")
        if self.centre_distance <= 2 * self.outer_radius:
            raise ValueError("centre_distance must exceed 2*outer_radius (rings would overlap)")
        return self


def ring_lattice(inner: float, outer: float, dx: float) -> np.ndarray:
    k = int(np.ceil(outer / dx)) + 1
    i = np.arange(-k, k + 1) * dx
    X, Y = np.meshgrid(i, i, indexing="xy")
    R = np.hypot(X, Y)
    keep = (R >= inner - 1e-9 * dx) & (R < outer - 1e-9 * dx)
    return np.column_stack([X[keep], Y[keep]])


class RubberRings(Case):
    """Two rubber rings colliding head-on (paper Fig 2-4)."""

    type = "rubber_rings"
    Params = RubberRingsParams

    @staticmethod
    def build(params: RubberRingsParams, dx: float) -> CaseGeometry:
        local = ring_lattice(params.inner_radius, params.outer_radius, dx)
        half = 0.5 * params.centre_distance
        bodies = []
        for name, cx, sign in (("ring_left", -half, 1.0), ("ring_right", half, -1.0)):
            x = local + np.array([cx, 0.0])
            v = np.zeros_like(x)
            v[:, 0] = sign * params.speed
            bodies.append(Body(name=name, material=params.material, x=x, v=v))
        on_axis = np.abs(local[:, 1]) < 0.5 * dx
        a_local = np.flatnonzero(on_axis)[np.argmax(local[on_axis, 0])]
        b_local = np.flatnonzero(on_axis)[np.argmin(local[on_axis, 0])]
        probes = {"A": ProbeRef("ring_left", int(a_local)), "B": ProbeRef("ring_right", int(b_local))}
        return CaseGeometry(bodies=bodies, probes=probes)


@hookimpl
def hydrosph_register_cases(registry):
    registry.add_case(RubberRings)
