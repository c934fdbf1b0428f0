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

from hydrosph.particles import Body, BodyEstimate, CaseEstimate, CaseGeometry, ProbeRef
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


#: above this many lattice rows the ring is counted from its area (relative error ~ dx / width)
_MAX_COUNTED_ROWS = 2_000_000


def ring_count(inner: float, outer: float, dx: float) -> int:
    """The number of sites :func:`ring_lattice` keeps, counted row by row without building the
    lattice: exact (the same tolerance of 1e-9 dx at both radii) up to 4e6 rows, then the
    annulus area over dx^2."""
    k = int(np.ceil(outer / dx)) + 1
    if k > _MAX_COUNTED_ROWS:
        return int(round(np.pi * (outer ** 2 - inner ** 2) / dx ** 2))
    i2 = np.arange(-k, k + 1, dtype=np.float64) ** 2

    def inside(radius: float) -> int:  # sites with i^2 + j^2 < (radius/dx - 1e-9)^2
        q = (radius / dx - 1e-9) ** 2 - i2
        half = np.ceil(np.sqrt(np.maximum(q, 0.0))) - 1  # largest |j| with j^2 < q
        return int(np.where(q > 0, 2 * half + 1, 0).sum())

    return inside(outer) - (inside(inner) if inner - 1e-9 * dx > 0 else 0)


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

    @staticmethod
    def estimate(params: RubberRingsParams, dx: float) -> CaseEstimate:
        """Both rings' lattice counts (:func:`ring_count`); across: (outer - inner) / dx."""
        n = ring_count(params.inner_radius, params.outer_radius, dx)
        across = (params.outer_radius - params.inner_radius) / dx
        return CaseEstimate(tuple(BodyEstimate(name, params.material, n, across)
                                  for name in ("ring_left", "ring_right")), params.speed)


@hookimpl
def hydrosph_register_cases(registry):
    registry.add_case(RubberRings)
