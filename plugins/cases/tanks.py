"""Water cases: hydrostatic tank, dam break, dam break through an elastic gate (Antoci et al.
2007; paper section 3.2) and dam break onto an elastic plate (Idelsohn et al. 2008; section 3.3).

Geometry conventions (every case):

* The tank floor is y = 0, its left wall x = 0. Fluid and solid particles sit on a square
  lattice of spacing dx, cell-centred in their rectangle (the first row at dx/2 from a wall),
  so a block of width w has round(w/dx) columns.
* A wall is ``layers`` rows of fixed particles of the ``wall`` material outside the wall line,
  the first at dx/2 (default 3 layers: the cubic-spline support is 2h = 2.6 dx). Their pressure
  comes from the fluid (term ``wall_pressure``); the soft repulsion of Eq 27-30 acts between
  fluid and walls within dd = dx, i.e. only once a fluid particle comes closer than its initial
  distance to the first layer.
* Water starts at rest in hydrostatic balance (density from Eq 8 with p = rho0 g depth) when
  gravity is enabled, so releasing it excites no pressure wave from the start-up.
* Clamps are extra rows of solid particles (``fixed``) inside the support: the gate's above its
  free length, the plate's below the floor; they carry the solid's stress but never move.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field, model_validator

from hydrosph.particles import Body, BodyEstimate, CaseEstimate, CaseGeometry, ProbeRef
from hydrosph.kinds import Case
from hydrosph.params import Params
from hydrosph.pluginmanager import hookimpl
from hydrosph.references import ReferenceCurve, Targets


def block_shape(x0: float, x1: float, y0: float, y1: float, dx: float) -> tuple[int, int]:
    """Columns and rows of :func:`block` (at least one each): round(width/dx), round(height/dx)."""
    return max(1, int(round((x1 - x0) / dx))), max(1, int(round((y1 - y0) / dx)))


def block(x0: float, x1: float, y0: float, y1: float, dx: float) -> np.ndarray:
    """Cell-centred lattice filling [x0, x1] x [y0, y1]: round(width/dx) x round(height/dx)."""
    nx, ny = block_shape(x0, x1, y0, y1, dx)
    X, Y = np.meshgrid(x0 + (np.arange(nx) + 0.5) * dx, y0 + (np.arange(ny) + 0.5) * dx,
                       indexing="xy")
    return np.column_stack([X.ravel(), Y.ravel()])


def block_count(x0: float, x1: float, y0: float, y1: float, dx: float) -> int:
    """The number of particles of :func:`block`, without building it."""
    nx, ny = block_shape(x0, x1, y0, y1, dx)
    return nx * ny


def across(dx: float, *sizes: float) -> float:
    """Particles across a body of these widths and heights: its smallest size over dx (below
    1 when dx is coarser than the body; :func:`block` would still make one row)."""
    return min(sizes) / dx


def _wall_rects(width: float, height: float, dx: float, layers: int, right: bool = True,
                floor_to: float | None = None) -> list[tuple[float, float, float, float]]:
    """The rectangles of :func:`tank_walls`: the floor first, then the left and right walls."""
    t = layers * dx
    floor_end = width if floor_to is None else floor_to
    rects = [(-t, floor_end + (t if right else 0.0), -t, 0.0), (-t, 0.0, 0.0, height)]
    if right:
        rects.append((floor_end, floor_end + t, 0.0, height))
    return rects


def tank_walls(width: float, height: float, dx: float, layers: int, right: bool = True,
               floor_to: float | None = None) -> np.ndarray:
    """Wall particles of an open tank: floor under [-L, floor_to + L(right)], left wall and
    (optionally) right wall up to ``height``; L = layers * dx."""
    return np.concatenate([block(*r, dx) for r in _wall_rects(width, height, dx, layers,
                                                                right, floor_to)])


def tank_walls_count(width: float, height: float, dx: float, layers: int, right: bool = True,
                     floor_to: float | None = None) -> int:
    """The number of particles of :func:`tank_walls`, without building them."""
    return sum(block_count(*r, dx) for r in _wall_rects(width, height, dx, layers, right,
                                                          floor_to))


def _columns_between(x0: float, nx: int, dx: float, a: float, b: float) -> int:
    """How many of a block's column centres x0 + (i + 0.5) dx (0 <= i < nx) lie in (a, b),
    evaluated with the same floating-point expression as :func:`block`."""
    def first(v: float, strict: bool) -> int:  # smallest i whose centre is > v (>= v)
        i = int(np.clip(np.floor((v - x0) / dx - 0.5), 0, nx))
        above = (lambda k: x0 + (k + 0.5) * dx > v) if strict else \
            (lambda k: x0 + (k + 0.5) * dx >= v)
        while i > 0 and above(i - 1):
            i -= 1
        while i < nx and not above(i):
            i += 1
        return i

    return max(0, first(b, False) - first(a, True))


class _TankBase(Params):
    fluid: str = Field("water", description="material of the fluid (under `materials:`)")
    wall: str = Field("wall", description="material of the tank walls")
    wall_layers: int = Field(3, ge=1, le=10, description="rows of wall particles [1] "
                             "(>= support/dx: 3 for the cubic spline with h = 1.3 dx)")


def _water_wall_bodies(p, water: np.ndarray, walls: np.ndarray) -> list[Body]:
    """The fluid body ``water`` (at rest, rho = rho0) and the fixed body ``walls``."""
    return [Body("water", p.fluid, water),
            Body("walls", p.wall, walls, fixed=np.ones(len(walls), dtype=bool))]


def _water_wall_estimates(p, water: int, water_across: int, walls: int) -> list[BodyEstimate]:
    """The estimates of the bodies of :func:`_water_wall_bodies` (walls: ``wall_layers``
    across)."""
    return [BodyEstimate("water", p.fluid, water, water_across),
            BodyEstimate("walls", p.wall, walls, p.wall_layers)]


class HydrostaticTankParams(_TankBase):
    type: Literal["hydrostatic_tank"] = "hydrostatic_tank"
    width: float = Field(0.2, gt=0, le=100, description="tank (and water) width [m]")
    depth: float = Field(0.1, gt=0, le=100, description="water depth [m]")
    height: float = Field(0.15, gt=0, le=100, description="wall height [m]")


class HydrostaticTank(Case):
    """Still water in a closed-bottom tank; the simplest wall test (gauge ``centre``)."""

    type = "hydrostatic_tank"
    Params = HydrostaticTankParams

    @staticmethod
    def build(p: HydrostaticTankParams, dx: float) -> CaseGeometry:
        water = block(0.0, p.width, 0.0, p.depth, dx)
        walls = tank_walls(p.width, p.height, dx, p.wall_layers)
        bodies = _water_wall_bodies(p, water, walls)
        return CaseGeometry(bodies=bodies, gauges={"centre": 0.5 * p.width},
                            hydrostatic={"water": p.depth})

    @staticmethod
    def estimate(p: HydrostaticTankParams, dx: float) -> CaseEstimate:
        """Exact counts (the same block sizes as :meth:`build`)."""
        return CaseEstimate(tuple(_water_wall_estimates(
            p, block_count(0.0, p.width, 0.0, p.depth, dx), across(dx, p.width, p.depth),
            tank_walls_count(p.width, p.height, dx, p.wall_layers))))


class DamBreakParams(_TankBase):
    type: Literal["dam_break"] = "dam_break"
    water_width: float = Field(0.146, gt=0, le=100, description="water column width [m]")
    water_height: float = Field(0.292, gt=0, le=100, description="water column height [m]")
    tank_width: float = Field(0.584, gt=0, le=100, description="tank width [m]")
    tank_height: float = Field(0.32, gt=0, le=100, description="wall height [m]")

    @model_validator(mode="after")
    def _fits(self):
        if self.water_width > self.tank_width:
            raise ValueError("water_width must not exceed tank_width")
        return self


class DamBreak(Case):
    """Water column collapsing in a tank (gauges at the left wall and mid-tank)."""

    type = "dam_break"
    Params = DamBreakParams

    @staticmethod
    def build(p: DamBreakParams, dx: float) -> CaseGeometry:
        water = block(0.0, p.water_width, 0.0, p.water_height, dx)
        walls = tank_walls(p.tank_width, p.tank_height, dx, p.wall_layers)
        return CaseGeometry(bodies=_water_wall_bodies(p, water, walls),
                            gauges={"left": dx, "middle": 0.5 * p.tank_width},
                            hydrostatic={"water": p.water_height})

    @staticmethod
    def estimate(p: DamBreakParams, dx: float) -> CaseEstimate:
        """Exact counts (the same block sizes as :meth:`build`)."""
        return CaseEstimate(tuple(_water_wall_estimates(
            p, block_count(0.0, p.water_width, 0.0, p.water_height, dx),
            across(dx, p.water_width, p.water_height),
            tank_walls_count(p.tank_width, p.tank_height, dx, p.wall_layers))))


def _gate_tip_curves(comp: str) -> tuple[ReferenceCurve, ...]:
    """The gate's references for one component: the experiment's two digitisations (targets)
    and every (method, digitisation) of the numerical comparators (reference/SOURCES.md)."""
    experiment = tuple(
        ReferenceCurve(label=f"experiment (Antoci 2007), digitisation {d}", probe="gate_tip",
                       component=comp, file=f"antoci2007_gate_tip_{comp}_experiment.csv",
                       value_column=f"{comp}_m", where={"digitisation": d}, target=True)
        for d in ("A", "B"))
    return experiment + (
        ReferenceCurve(label="{method} ({digitisation})", probe="gate_tip", component=comp,
                       file="antoci_gate_tip_numerical_comparators.csv", value_column="disp_m",
                       where={"component": comp}, expand=("method", "digitisation")),)


class ElasticGateParams(_TankBase):
    type: Literal["elastic_gate"] = "elastic_gate"
    solid: str = Field("rubber", description="material of the gate")
    water_width: float = Field(0.1, gt=0, le=10, description="water width [m] (paper: 0.1)")
    water_height: float = Field(0.14, gt=0, le=10, description="water height [m] (paper: 0.14)")
    gate_height: float = Field(0.079, gt=0, le=10,
                               description="free length of the gate [m] (paper: 0.079)")
    gate_thickness: float = Field(0.005, gt=0, le=1,
                                  description="gate thickness [m] (paper: 0.005)")
    clamp_rows: int = Field(3, ge=1, le=20,
                            description="rows of clamped gate particles above the free length [1]")
    tank_height: float = Field(0.16, gt=0, le=10, description="height of the walls [m]")
    outlet_length: float = Field(0.4, ge=0, le=10,
                                 description="length of floor downstream of the gate [m]")
    gauge_x: float = Field(0.05, ge=0, le=10, description="x of the water-level gauge [m]")

    @model_validator(mode="after")
    def _fits(self):
        if self.gate_height >= self.water_height:
            raise ValueError("gate_height must be below water_height (the wall above holds it)")
        if self.tank_height <= self.water_height:
            raise ValueError("tank_height must exceed water_height")
        return self


class ElasticGate(Case):
    """Dam break through an elastic gate clamped at its top (Antoci et al. 2007).

    Water fills [0, 0.1] x [0, 0.14] against the left wall; the gate fills
    [0.1, 0.1 + thickness] x [0, 0.079] (free lower end on the floor line, no gap), with
    ``clamp_rows`` fixed rows above it; a rigid wall of the same thickness (at least
    ``wall_layers`` rows) continues from the clamp up to ``tank_height`` and holds the water above
    the gate. The floor runs from the left wall to ``outlet_length`` past the gate, where it ends
    (the water falls off). Probe ``gate_tip``: the gate particle nearest the middle of its free
    end; gauge ``tank``: the water level at ``gauge_x``.
    """

    type = "elastic_gate"
    Params = ElasticGateParams
    #: ``hydrosph compare``: the tip against the experiment and other methods (paper's Fig 7)
    reference_curves = _gate_tip_curves("dx") + _gate_tip_curves("dy")
    reference_targets = Targets(peak=0.10, t_peak=0.02)

    @staticmethod
    def layout(p: ElasticGateParams, dx: float) -> dict:
        """The rectangles (x0, x1, y0, y1) of the water, the gate (its clamp included) and the
        walls, and the top of the gate's free length, as :meth:`build` fills them."""
        x_gate = p.water_width
        thick = max(1, int(round(p.gate_thickness / dx))) * dx
        free_top = max(1, int(round(p.gate_height / dx))) * dx
        top = free_top + p.clamp_rows * dx
        wall_thick = max(thick, p.wall_layers * dx)
        walls = _wall_rects(x_gate, p.tank_height, dx, p.wall_layers, right=False,
                            floor_to=x_gate + thick + p.outlet_length)
        walls.append((x_gate, x_gate + wall_thick, top, p.tank_height))
        return {"water": (0.0, x_gate, 0.0, p.water_height), "gate": (x_gate, x_gate + thick,
                0.0, top), "walls": walls, "free_top": free_top, "thick": thick}

    @staticmethod
    def build(p: ElasticGateParams, dx: float) -> CaseGeometry:
        lay = ElasticGate.layout(p, dx)
        water = block(*lay["water"], dx)
        gate = block(*lay["gate"], dx)
        fixed = gate[:, 1] > lay["free_top"]
        walls = np.concatenate([block(*r, dx) for r in lay["walls"]])
        bodies = _water_wall_bodies(p, water, walls)
        bodies.append(Body("gate", p.solid, gate, fixed=fixed))
        tip = np.flatnonzero(~fixed)
        bottom = tip[np.abs(gate[tip, 1] - gate[tip, 1].min()) < 0.5 * dx]
        centre = p.water_width + 0.5 * lay["thick"]
        k = int(bottom[np.argmin(np.abs(gate[bottom, 0] - centre))])
        return CaseGeometry(bodies=bodies, probes={"gate_tip": ProbeRef("gate", k)},
                            gauges={"tank": p.gauge_x}, hydrostatic={"water": p.water_height})

    @staticmethod
    def estimate(p: ElasticGateParams, dx: float) -> CaseEstimate:
        """Exact counts (the rectangles of :meth:`layout`); the gate's across: its thickness
        (or free length) over dx."""
        lay = ElasticGate.layout(p, dx)
        bodies = _water_wall_estimates(
            p, block_count(*lay["water"], dx), across(dx, p.water_width, p.water_height),
            sum(block_count(*r, dx) for r in lay["walls"]))
        bodies.append(BodyEstimate("gate", p.solid, block_count(*lay["gate"], dx),
                                   across(dx, p.gate_thickness, p.gate_height)))
        return CaseEstimate(tuple(bodies))


class ElasticPlateParams(_TankBase):
    type: Literal["elastic_plate"] = "elastic_plate"
    solid: str = Field("plate", description="material of the plate")
    water_width: float = Field(0.146, gt=0, le=10, description="water column width [m]")
    water_height: float = Field(0.292, gt=0, le=10, description="water column height [m]")
    tank_width: float = Field(0.584, gt=0, le=10, description="tank width [m]")
    tank_height: float = Field(0.32, gt=0, le=10, description="wall height [m]")
    plate_height: float = Field(0.08, gt=0, le=10, description="plate height [m]")
    plate_thickness: float = Field(0.012, gt=0, le=1, description="plate thickness [m]")
    plate_centre: float = Field(0.292, gt=0, le=10,
                                description="x of the plate's centre line [m] (mid-tank)")
    gauge_x: float = Field(0.1, ge=0, le=10, description="x of the water-level gauge [m]")

    @model_validator(mode="after")
    def _fits(self):
        half = 0.5 * self.plate_thickness
        if not self.water_width < self.plate_centre - half < self.plate_centre + half < self.tank_width:
            raise ValueError("the plate must stand between the water column and the right wall")
        return self


class ElasticPlate(Case):
    """Dam break onto an elastic plate clamped at its base (Idelsohn et al. 2008, section 7.2).

    Tank [0, 0.584] x [0, 0.32]; water [0, 0.146] x [0, 0.292]; plate 0.012 x 0.08 standing on
    the floor, centred at x = 0.292 (its left face at 0.286 m, as in the public script named in
    reference/SOURCES.md); it continues ``wall_layers`` rows into the floor as its fixed
    clamp (the floor's wall particles there are left out). Probe ``plate_tip``: the plate particle
    nearest the middle of its top; gauge ``column``: the water level at ``gauge_x``.
    """

    type = "elastic_plate"
    Params = ElasticPlateParams
    #: ``hydrosph compare``: the tip against PFEM (the target), the paper's SPH and every method
    #: of the other numerical results (paper's Fig 11; reference/SOURCES.md)
    reference_curves = (
        ReferenceCurve(label="PFEM (Idelsohn 2008)", probe="plate_tip", component="dx",
                       file="idelsohn2008_obstacle_tip_dx.csv", value_column="dx_m", target=True),
        ReferenceCurve(label="SPH (Liu, Shao & Li 2013)", probe="plate_tip", component="dx",
                       file="liu2013_obstacle_tip_dx.csv", value_column="dx_m"),
        ReferenceCurve(label="{method}", probe="plate_tip", component="dx",
                       file="obstacle_tip_dx_other_numerical.csv", value_column="dx_m",
                       expand=("method",)),
    )
    reference_targets = Targets(peak=0.10, onset=0.01)

    @staticmethod
    def layout(p: ElasticPlateParams, dx: float) -> dict:
        """The rectangles (x0, x1, y0, y1) of the water, the plate (its clamp below the floor
        included) and the tank walls (before the plate's clamp is cut out of the floor)."""
        nthick = max(1, int(round(p.plate_thickness / dx)))
        x0 = p.plate_centre - 0.5 * nthick * dx
        x1 = x0 + nthick * dx
        return {"water": (0.0, p.water_width, 0.0, p.water_height),
                "plate": (x0, x1, -p.wall_layers * dx, p.plate_height),
                "walls": _wall_rects(p.tank_width, p.tank_height, dx, p.wall_layers)}

    @staticmethod
    def build(p: ElasticPlateParams, dx: float) -> CaseGeometry:
        lay = ElasticPlate.layout(p, dx)
        water = block(*lay["water"], dx)
        plate = block(*lay["plate"], dx)
        fixed = plate[:, 1] < 0.0
        walls = np.concatenate([block(*r, dx) for r in lay["walls"]])
        x0, x1 = lay["plate"][:2]
        inside = (walls[:, 0] > x0) & (walls[:, 0] < x1) & (walls[:, 1] < 0.0)
        walls = walls[~inside]
        bodies = _water_wall_bodies(p, water, walls)
        bodies.append(Body("plate", p.solid, plate, fixed=fixed))
        top = np.flatnonzero(np.abs(plate[:, 1] - plate[:, 1].max()) < 0.5 * dx)
        k = int(top[np.argmin(np.abs(plate[top, 0] - p.plate_centre))])
        return CaseGeometry(bodies=bodies, probes={"plate_tip": ProbeRef("plate", k)},
                            gauges={"column": p.gauge_x}, hydrostatic={"water": p.water_height})

    @staticmethod
    def estimate(p: ElasticPlateParams, dx: float) -> CaseEstimate:
        """Exact counts (the rectangles of :meth:`layout`, less the floor columns under the
        plate); the plate's across: its thickness (or height) over dx."""
        lay = ElasticPlate.layout(p, dx)
        floor = lay["walls"][0]           # the only wall rectangle below y = 0
        nx, ny = block_shape(*floor, dx)
        cut = ny * _columns_between(floor[0], nx, dx, *lay["plate"][:2])
        walls = sum(block_count(*r, dx) for r in lay["walls"]) - cut
        bodies = _water_wall_estimates(
            p, block_count(*lay["water"], dx), across(dx, p.water_width, p.water_height), walls)
        bodies.append(BodyEstimate("plate", p.solid, block_count(*lay["plate"], dx),
                                   across(dx, p.plate_thickness, p.plate_height)))
        return CaseEstimate(tuple(bodies))


@hookimpl
def hydrosph_register_cases(registry):
    for case in (HydrostaticTank, DamBreak, ElasticGate, ElasticPlate):
        registry.add_case(case)
