"""The density-ratio-free fluid-solid coupling (term interface_coupling, with its companion
interface_pressure): against a naive reference, momentum of the coupled system, independence
of the solid's density, and with the multirate integrator."""

import sys
from pathlib import Path

import numpy as np
import pytest

import hydrosph
from hydrosph.simulation import Simulation
from hydrosph.testing import base_config, naive

sys.path.insert(0, str(Path(__file__).parent))
from test_fluid import H, MATERIALS, split  # noqa: E402

G = (0.4, -9.81)
TERMS = {"eos": {"fluid_min_pressure": 0.0}, "gravity": {"gx": G[0], "gy": G[1]},
         "interface_coupling": {}}


def build(terms=TERMS, materials=MATERIALS, seed=31, solid_density=None, **time):
    bodies, x, v, rho, tau, nw = split("rubber", seed=seed, jitter=0.2)
    mats = {k: dict(v) for k, v in materials.items()}
    if solid_density is not None:   # a denser rubber: the same volumes, rho scaled
        scale = solid_density / mats["rubber"]["density"]
        mats["rubber"]["density"] = solid_density
        bodies[1].rho = bodies[1].rho * scale
    extra = {"time": {"dt": 1e-5, "t_end": 1.0, **time}} if time else {}
    cfg = hydrosph.load_config(base_config(terms, materials=mats, **extra))
    return Simulation(cfg, bodies=bodies), x, rho, nw


def test_solid_pressure_is_the_adami_extrapolation():
    sim, x, rho, nw = build()
    sim.evaluate()
    _, r, w, g = naive.pairs(x, H)
    is_solid = np.arange(len(x)) >= nw
    p = np.maximum(40.0 ** 2 * (rho - 1000.0), 0.0)
    p[is_solid] = 0.0
    ref, den = naive.wall_pressure(x, p, rho, w, is_solid, ~is_solid, g=G)
    got = sim.store.by_id("p_fs")
    np.testing.assert_allclose(got[is_solid], ref[is_solid], rtol=1e-10,
                               atol=1e-10 * np.abs(ref).max())
    assert np.abs(ref[is_solid]).max() > 0


def test_the_coupling_conserves_momentum_and_ignores_the_solid_density():
    """The pair force is one expression seen from both sides: sum m a = 0 over the coupled
    system; and the water's acceleration is the same for a rubber 2.5x denser (the solid's
    mass and stress do not enter)."""
    sim, *_ = build()
    sim.evaluate()
    A = sim.store.arrays
    grav = np.array(G) * A["m"].sum()
    total = (A["m"][:, None] * A["a"]).sum(axis=0) - grav
    scale = (A["m"][:, None] * np.abs(A["a"])).sum(axis=0)
    assert np.abs(total).max() < 1e-13 * scale.max()
    water = sim.store.by_id("phase") == 0
    dense, *_ = build(solid_density=2750.0)
    dense.evaluate()
    np.testing.assert_allclose(dense.store.by_id("a")[water], sim.store.by_id("a")[water],
                               rtol=1e-12, atol=1e-12 * np.abs(sim.store.by_id("a")).max())


def test_eq12_across_materials_does_depend_on_the_solid_density():
    """The comparison the new coupling is for: with momentum (Eq 12) across materials the
    water is pushed harder by a denser solid."""
    terms = {"eos": {"fluid_min_pressure": 0.0}, "momentum": {}}
    a, *_ = build(terms)
    b, *_ = build(terms, solid_density=2750.0)
    a.evaluate()
    b.evaluate()
    water = a.store.by_id("phase") == 0
    assert not np.allclose(a.store.by_id("a")[water], b.store.by_id("a")[water], rtol=1e-3)


@pytest.mark.parametrize("integrator, substeps", [("leapfrog", 1), ("multirate", 3)])
def test_momentum_of_a_free_block_over_many_steps(integrator, substeps):
    terms = {"eos": {"fluid_min_pressure": 0.0}, "continuity": {}, "interface_coupling": {},
             "momentum": {"between": [["fluid", "fluid"], ["solid", "solid"]]},
             "velocity_gradient": {"on": ["solid"]}, "jaumann": {"on": ["solid"]},
             "repulsion": {"between": [["fluid", "solid"]]}}
    sim, *_ = build(terms, integrator=integrator, solid_substeps=substeps)
    A = sim.store.arrays
    p0 = (A["m"][:, None] * A["v"]).sum(axis=0)
    impulse = 0.0
    dt = 3e-5 if integrator == "multirate" else 1e-5
    for _ in range(60):
        sim.step(dt)
        impulse += dt * (A["m"][:, None] * np.abs(A["a"])).sum(axis=0).max()
    assert np.abs((A["m"][:, None] * A["v"]).sum(axis=0) - p0).max() < 1e-14 * impulse
    assert np.isfinite(A["x"]).all()
