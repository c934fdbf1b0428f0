"""Your own problem from YAML (issue 21): the ``bodies`` case and its geometry.

The shipped cases written as ``type: bodies`` configs (configs/bodies/) build bit-identical
particles to their case plugins; shapes sample and answer "inside" as documented; every
geometry mistake is one message naming the body and the field, exit 2, nothing written."""

from pathlib import Path

import numpy as np
import pytest

from hydrosph.config import load_config
from hydrosph.geometry import Annulus, Circle, Polygon, Rectangle, Subtract, Union, Walls
from hydrosph.pluginmanager import registry_or_default
from hydrosph.runs.bodies import build_geometry, build_particles

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ["hydrostatic_tank", "dam_break", "elastic_gate", "elastic_plate_impact",
           "rubber_rings"]


def particles(path: Path, overrides=()):
    reg = registry_or_default(None)
    cfg = load_config(path, list(overrides))
    geo = build_geometry(cfg, reg, None, cfg.dx)
    return geo, build_particles(cfg, reg, geo, cfg.dx)


@pytest.mark.parametrize("name", SHIPPED)
def test_a_shipped_case_as_bodies_builds_the_same_particles(name):
    """Positions, velocities, densities (the hydrostatic start), masses, clamps, bodies,
    materials, probes and gauges: equal bit for bit."""
    geo_a, a = particles(ROOT / "configs" / f"{name}.yaml")
    geo_b, b = particles(ROOT / "configs" / "bodies" / f"{name}.yaml")
    assert [(g.name, g.material) for g in geo_a.bodies] == \
        [(g.name, g.material) for g in geo_b.bodies]
    A, B = a.store.arrays, b.store.arrays
    for field in ("x", "v", "rho", "m", "fixed", "group", "phase", "mat"):
        assert np.array_equal(A[field], B[field]), field
    assert geo_a.probes == geo_b.probes
    assert geo_a.gauges == geo_b.gauges
    assert geo_a.hydrostatic == geo_b.hydrostatic


def test_the_rings_as_bodies_match_at_the_quick_preset_too():
    _, a = particles(ROOT / "configs" / "rubber_rings.yaml", ["dx=0.001"])
    _, b = particles(ROOT / "configs" / "bodies" / "rubber_rings.yaml", ["dx=0.001"])
    assert np.array_equal(a.store.arrays["x"], b.store.arrays["x"])
    assert a.store.n == 4408


# ------------------------------------------------------------------------------ the shapes
def test_a_rectangle_fills_its_cells_and_knows_its_count():
    r = Rectangle(0.0, 0.0, 0.2, 0.1)
    x = r.sample(0.01)
    assert len(x) == r.count(0.01) == 200
    assert np.allclose(x.min(axis=0), [0.005, 0.005]) and np.allclose(x.max(axis=0),
                                                                      [0.195, 0.095])
    assert r.contains(x).all()


def test_a_circle_and_an_annulus_hold_their_area():
    for shape, area in ((Circle([0.1, 0.2], 0.05), np.pi * 0.05 ** 2),
                        (Annulus([0, 0], 0.03, 0.04), np.pi * (0.04 ** 2 - 0.03 ** 2))):
        for lattice in ("square", "hexagonal"):
            n = len(shape.sample(5e-4, lattice))
            cell = 5e-4 ** 2 * (np.sqrt(3) / 2 if lattice == "hexagonal" else 1)
            assert abs(n * cell / area - 1) < 0.01, (shape, lattice)


def test_a_hexagonal_lattice_has_six_neighbours_at_dx():
    from scipy.spatial import cKDTree

    x = Circle([0, 0], 0.1).sample(0.01, "hexagonal")
    d, _ = cKDTree(x).query(x, k=7)
    inner = np.hypot(*x.T) < 0.07
    assert np.allclose(d[inner, 1:], 0.01)


def test_a_polygon_is_inside_tested_and_a_crossing_one_refused():
    tri = Polygon([[0, 0], [1, 0], [0, 1]])
    assert list(tri.contains(np.array([[0.2, 0.2], [0.8, 0.8]]))) == [True, False]
    assert abs(len(tri.sample(0.01)) * 1e-4 - 0.5) < 0.01
    with pytest.raises(ValueError, match="not simple"):
        Polygon([[0, 0], [1, 1], [1, 0], [0, 1]])


def test_union_and_subtract():
    a, b = Rectangle(0, 0, 0.1, 0.1), Rectangle(0.1, 0, 0.2, 0.1)
    u = Union([a, b]).sample(0.01)
    assert len(u) == 200 and len(np.unique(u.round(9), axis=0)) == 200
    s = Subtract(Rectangle(0, 0, 0.2, 0.1), Rectangle(0.05, 0, 0.15, 0.05)).sample(0.01)
    assert len(s) == 200 - 50


def test_walls_of_a_polygon_line_its_outline_and_stay_open_on_top():
    """A V-shaped tank: its walls are outside it, within 3 dx of it, none above its top."""
    dx = 0.01
    tank = Polygon([[0, 0.2], [0.2, 0.0], [0.4, 0.2], [0.4, 0.4], [0, 0.4]])
    w = Walls(tank, 3, dx, ["top"])
    x = w.sample(dx)
    assert len(x) > 0 and not tank.contains(x).any() and (x[:, 1] <= 0.4 + 1e-12).all()
    import shapely

    dist = shapely.distance(tank.poly, shapely.points(x))
    assert dist.max() <= 3 * dx * np.sqrt(2) + 1e-12  # (sites on the outline: walls)
    # every site of the lattice in that band is a wall particle: no holes
    band = shapely.difference(tank.poly.buffer(2.5 * dx, join_style="mitre"), tank.poly)
    lo, hi = w.bounds()
    from hydrosph.geometry import lattice_sites

    sites = lattice_sites(lo, hi, dx, tank.anchor(), tank.shift)
    inside = shapely.contains_xy(band, sites[:, 0], sites[:, 1]) & (sites[:, 1] < 0.4)
    assert inside.sum() > 0 and w.contains(sites[inside]).all()
