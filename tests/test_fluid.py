"""Fluid, wall and fluid-solid interface terms against naive references, and their properties."""

import numpy as np
import pytest

import hydrosph
from hydrosph.simulation import Simulation
from hydrosph.testing import DX, H_FACTOR, base_config, naive, tiny_case

H = H_FACTOR * DX
MATERIALS = {
    "water": {"type": "fluid", "density": 1000.0, "sound_speed": 40.0, "viscosity": 0.5},
    "wall": {"type": "wall", "density": 1000.0, "sound_speed": 40.0},
    "rubber": {"type": "elastic_solid", "density": 1100.0, "sound_speed": 60.0,
               "shear_modulus": 1e6},
}


def split(kind_low: str, seed: int, jitter: float = 0.3):
    """A disordered block: lower rows of material ``kind_low``, the rest water."""
    case = tiny_case(seed=seed, jitter=jitter)
    x, v, rho, tau = case.x, case.v, case.rho, case.tau
    low = x[:, 1] < 4.5 * DX
    order = np.concatenate([np.flatnonzero(~low), np.flatnonzero(low)])
    x, v, rho, tau, low = x[order], v[order], rho[order], tau[order], low[order]
    nw = int((~low).sum())
    bodies = [hydrosph.Body("fluid_body", "water", x[:nw], v[:nw], rho=rho[:nw])]
    if kind_low == "wall":
        bodies.append(hydrosph.Body("tank", "wall", x[nw:], fixed=np.ones(len(x) - nw, bool)))
        v = v.copy()
        v[nw:] = 0.0
        rho = rho.copy()
        rho[nw:] = 1000.0
    else:
        bodies.append(hydrosph.Body("solid_body", kind_low, x[nw:], v[nw:], rho=rho[nw:]))
    return bodies, x, v, rho, tau, nw


def run_terms(terms, bodies, tau=None, nw=None):
    cfg = hydrosph.load_config(base_config(terms, materials=MATERIALS))
    sim = Simulation(cfg, bodies=bodies)
    if tau is not None:
        sim.store.arrays["tau"][nw:] = tau[nw:]  # stress on the solid only
    sim.evaluate()
    return sim


def test_wall_pressure_matches_adami_extrapolation():
    bodies, x, v, rho, tau, nw = split("wall", seed=11)
    sim = run_terms({"eos": {}, "wall_pressure": {"no_tension": False},
                     "gravity": {"gx": 1.5, "gy": -9.81}}, bodies)
    _, r, w, g = naive.pairs(x, H)
    is_wall = np.arange(len(x)) >= nw
    p = 40.0**2 * (rho - 1000.0)
    ref, den = naive.wall_pressure(x, p, rho, w, is_wall, ~is_wall, g=(1.5, -9.81),
                                   no_tension=False)
    np.testing.assert_allclose(sim.store.arrays["p"], ref, rtol=1e-10, atol=1e-9 * abs(ref).max())
    np.testing.assert_allclose(sim.store.arrays["wall_weight"][is_wall], den[is_wall], rtol=1e-12)
    assert (ref[is_wall & (den > 0)] < 0).any()  # the clipped variant differs on these
    clipped = run_terms({"eos": {}, "wall_pressure": {}, "gravity": {"gx": 1.5, "gy": -9.81}},
                        bodies).store.arrays["p"]
    np.testing.assert_allclose(clipped, np.where(is_wall, np.maximum(ref, 0), ref), atol=1e-9 * abs(ref).max())


def test_wall_pressure_without_gravity_is_the_kernel_average():
    bodies, x, v, rho, tau, nw = split("wall", seed=12)
    sim = run_terms({"eos": {}, "wall_pressure": {"no_tension": False}}, bodies)
    _, r, w, g = naive.pairs(x, H)
    is_wall = np.arange(len(x)) >= nw
    ref, _ = naive.wall_pressure(x, 40.0**2 * (rho - 1000.0), rho, w, is_wall, ~is_wall,
                                 no_tension=False)
    np.testing.assert_allclose(sim.store.arrays["p"], ref, rtol=1e-10, atol=1e-9 * abs(ref).max())


@pytest.mark.parametrize("kgc", [False, True])
def test_viscosity_matches_eq13_14(kgc):
    bodies, x, v, rho, tau, nw = split("wall", seed=13)
    terms = {"viscosity": {}}
    if kgc:
        terms["kgc"] = {}
    sim = run_terms(terms, bodies)
    m = sim.store.arrays["m"]
    _, r, w, g = naive.pairs(x, H)
    gc = naive.corrected(g, naive.kgc_matrix(x, m, rho, H)) if kgc else g
    eps = naive.strain_rate(v, m, rho, gc)
    is_fluid = np.arange(len(x)) < nw
    eps[~is_fluid] = 0.0   # computed on fluid rows only
    np.testing.assert_allclose(sim.store.arrays["strain_rate"], eps, rtol=1e-9,
                               atol=1e-10 * abs(eps).max())
    mu = np.where(is_fluid, 0.5, 0.0)
    mask = np.ones((len(x), len(x)))
    mask[nw:, nw:] = 0.0  # no wall-wall pairs
    ref = naive.viscosity(eps, mu, rho, m, g * mask[..., None])
    ref[~is_fluid] = 0.0    # walls have no rates
    np.testing.assert_allclose(sim.store.arrays["a"], ref, rtol=1e-9, atol=1e-10 * abs(ref).max())


def test_strain_rate_is_zero_for_rigid_motion_and_traceless_form():
    bodies, x, v, rho, tau, nw = split("rubber", seed=14, jitter=0.0)
    omega, u0 = 3.0, np.array([0.4, -0.2])
    for b in bodies:
        b.v = u0 + omega * np.column_stack([-b.x[:, 1], b.x[:, 0]])
    sim = run_terms({"viscosity": {}, "kgc": {"min_determinant": 0.0}}, bodies)
    eps = sim.store.arrays["strain_rate"]
    assert np.abs(eps).max() < 1e-9  # KGC: exact for linear fields, rotation has no strain


def test_artificial_viscosity_uses_fluid_coefficients_for_pairs_with_fluid():
    bodies, x, v, rho, tau, nw = split("rubber", seed=15)
    sim = run_terms({"artificial_viscosity": {"alpha": 1.0, "beta": 2.0, "fluid_alpha": 0.1,
                                              "fluid_beta": 0.0}}, bodies)
    A = sim.store.arrays
    _, r, w, g = naive.pairs(x, H)
    fluid = np.arange(len(x)) < nw
    anyf = fluid[:, None] | fluid[None, :]
    ref = naive.artificial_viscosity(x, v, rho, A["c0"], A["m"], H, g,
                                     np.where(anyf, 0.1, 1.0), np.where(anyf, 0.0, 2.0))
    np.testing.assert_allclose(A["a"], ref, rtol=1e-9, atol=1e-10 * abs(ref).max())


@pytest.mark.parametrize("gradient", ["plain", "symmetric"])
def test_fluid_solid_forces_are_equal_and_opposite(gradient):
    """CD-FSIT: the total force of the fluid on the solid is minus that of the solid on the
    fluid, to round-off, for every force term together (pressure and stress, artificial
    viscosity, viscosity, repulsion)."""
    bodies, x, v, rho, tau, nw = split("rubber", seed=16)
    bodies[1].x = bodies[1].x + np.array([0.0, 0.4 * DX])  # squeeze: repulsion active
    fsi = [["fluid", "solid"]]
    terms = {"kgc": {}, "eos": {},
             "momentum": {"between": fsi, "gradient": gradient},
             "artificial_viscosity": {"between": fsi, "fluid_alpha": 0.1, "gradient": gradient},
             "viscosity": {"between": fsi, "gradient": gradient},
             "repulsion": {"between": fsi}}
    sim = run_terms(terms, bodies, tau=tau, nw=nw)
    A = sim.store.arrays
    f = A["m"][:, None] * A["a"]
    on_solid, on_fluid = f[nw:].sum(axis=0), f[:nw].sum(axis=0)
    scale = np.abs(f).sum(axis=0)
    assert np.all(np.abs(on_solid) > 1e-3 * scale)          # a real interface force
    assert np.all(np.abs(on_solid + on_fluid) < 1e-12 * scale)


def test_walls_have_no_rates_and_keep_rho0():
    bodies, x, v, rho, tau, nw = split("wall", seed=17)
    sim = run_terms({"eos": {}, "continuity": {}, "momentum": {}, "wall_pressure": {},
                     "gravity": {}}, bodies)
    A = sim.store.arrays
    for name in ("a", "drho"):
        assert np.all(A[name][nw:] == 0)
    assert np.all(A["rho"][nw:] == 1000.0)
    assert np.abs(A["a"][:nw]).max() > 0


def test_override_needs_an_earlier_owner_and_no_reader_in_between(registry):
    from hydrosph.errors import PlanError
    from hydrosph.scheduler import build_plan
    from hydrosph.terms import TermParams

    P = registry.terms["wall_pressure"].obj.Params
    with pytest.raises(PlanError, match="overrides field 'p'.*no enabled term writes it"):
        build_plan({"wall_pressure": P()}, registry)
    plan = build_plan({"eos": TermParams(), "wall_pressure": P()}, registry)
    assert "overrides p on its particles" in plan.explain()


def test_yaml_on_key_is_a_key_not_a_boolean(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("dx: 0.01\nmaterials: {s: {type: elastic_solid, density: 1000, "
                    "shear_modulus: 1, sound_speed: 1}}\ntime: {dt: 1.0e-5, t_end: 1.0e-4}\n"
                    "output: {every: 1.0e-4}\nterms:\n  gravity: {enabled: true, on: [s]}\n")
    cfg = hydrosph.load_config(path)
    assert cfg.terms.gravity.on == ["s"]


def test_eos_fluid_min_pressure_bounds_only_the_fluid():
    bodies, x, v, rho, tau, nw = split("rubber", seed=18)
    p_free = run_terms({"eos": {}}, bodies).store.arrays["p"]
    p = run_terms({"eos": {"fluid_min_pressure": 0.0}}, bodies).store.arrays["p"]
    fluid = np.arange(len(x)) < nw
    assert (p_free[fluid] < 0).any() and (p_free[~fluid] < 0).any()
    np.testing.assert_array_equal(p[fluid], np.maximum(p_free[fluid], 0.0))
    np.testing.assert_array_equal(p[~fluid], p_free[~fluid])   # solids keep their tension


def test_density_floor_bounds_only_the_fluid_after_a_step():
    """density_floor (constraint stage): rho = max(rho, rho0 + p_min / c0^2) on fluid rows only,
    applied to the new state after each step (not inside the rate evaluation)."""
    bodies, x, v, rho, tau, nw = split("rubber", seed=19)
    fluid = np.arange(len(x)) < nw
    cfg = hydrosph.load_config(base_config(
        {"eos": {"fluid_min_pressure": -200.0}, "density_floor": {}}, materials=MATERIALS))
    sim = Simulation(cfg, bodies=bodies)
    A = sim.store.arrays
    assert A["rho"][fluid].min() >= 1000.0 - 200.0 / 40.0**2     # applied at set-up too
    A["rho"][...] = rho
    before = A["rho"].copy()
    assert (before[fluid] < 1000.0 - 200.0 / 40.0**2).any() and (before[~fluid] < 1100.0).any()
    sim.evaluate()
    np.testing.assert_array_equal(A["rho"], before)            # not part of the rates
    sim.apply_constraints()
    floor = 1000.0 - 200.0 / 40.0**2                            # rho0 + p_min / c0^2
    np.testing.assert_array_equal(A["rho"][fluid], np.maximum(before[fluid], floor))
    np.testing.assert_array_equal(A["rho"][~fluid], before[~fluid])   # solids untouched
    assert "bounds rho after each step; follows the parameters of eos; on fluid" in sim.plan.explain()


def test_density_floor_keeps_an_expanding_splash_finite():
    """A free water blob flying apart (no tension): continuity alone drives its density far below
    rho0 (its volumes m/rho inflate); with the floor rho >= rho0 and the mass is unchanged."""
    n = 8
    g = (np.arange(n) - (n - 1) / 2) * DX
    X, Y = np.meshgrid(g, g)
    x = np.column_stack([X.ravel(), Y.ravel()])
    v = 200.0 * x                                               # radial: div v = 400 s-1
    terms = {"eos": {"fluid_min_pressure": 0.0}, "continuity": {}, "momentum": {}}
    out = {}
    for floor in (False, True):
        t = dict(terms, **({"density_floor": {}} if floor else {}))
        cfg = hydrosph.load_config(base_config(t, materials=MATERIALS,
                                               time={"dt": 2e-6, "t_end": 1e-3}))
        sim = Simulation(cfg, bodies=[hydrosph.Body("blob", "water", x, v)])
        m0 = sim.store.arrays["m"].sum()
        for _ in range(150):
            sim.step(2e-6)
        out[floor] = sim.store.arrays["rho"].copy()
        assert sim.store.arrays["m"].sum() == m0
    assert out[False].min() < 950.0                              # the drift the floor removes
    assert out[True].min() >= 1000.0


def test_density_floor_needs_a_pressure_bound():
    from hydrosph.errors import ConfigError

    bodies, *_ = split("rubber", seed=20)

    def sim(terms):
        cfg = hydrosph.load_config(base_config(terms, materials=MATERIALS))
        return Simulation(cfg, bodies=bodies, compile=False)

    for terms, msg in (
            ({"eos": {}, "density_floor": {}}, "terms.eos.fluid_min_pressure is null"),
            ({"eos": {}, "density_floor": {"pressure": 0.0}}, "fluid_min_pressure is null"),
            ({"eos": {"fluid_min_pressure": -100.0}, "density_floor": {"pressure": 0.0}},
             "pressure = 0 Pa is above terms.eos.fluid_min_pressure = -100 Pa"),
            ({"density_floor": {}}, "required when no `eos` term is enabled")):
        with pytest.raises(ConfigError, match=msg):
            sim(terms)
    sim({"eos": {"fluid_min_pressure": 0.0}, "density_floor": {"pressure": -50.0}})


def test_density_floor_never_touches_solids_even_when_asked():
    bodies, x, v, rho, tau, nw = split("rubber", seed=21)
    cfg = hydrosph.load_config(base_config(
        {"eos": {"fluid_min_pressure": 0.0}, "density_floor": {"on": ["water", "rubber"]}},
        materials=MATERIALS))
    sim = Simulation(cfg, bodies=bodies)
    A = sim.store.arrays
    A["rho"][...] = rho
    sim.apply_constraints()
    np.testing.assert_array_equal(A["rho"][nw:], rho[nw:])
    np.testing.assert_array_equal(A["rho"][:nw], np.maximum(rho[:nw], 1000.0))
