"""The total-Lagrangian solid (term total_lagrangian, beyond the paper): naive reference, exact
linear deformations at every particle, no stress under rigid rotation, momentum conservation."""

import numpy as np
import pytest

import hydrosph
from hydrosph.fields import FLUID
from hydrosph.simulation import Simulation
from hydrosph.testing import DX, H_FACTOR, base_config, naive

H = H_FACTOR * DX
TERMS = {"eos": {}, "continuity": {}, "total_lagrangian": {"hourglass": 0.0}}


def block(seed, jitter=0.25, n=12):
    rng = np.random.default_rng(seed)
    g = np.arange(n) * DX
    X, Y = np.meshgrid(g, g)
    x0 = np.column_stack([X.ravel(), Y.ravel()]) + rng.uniform(-jitter, jitter, (n * n, 2)) * DX
    return x0, rng


def deformed(x0, x, rho=None, terms=TERMS):
    """A simulation whose bodies start at x0 (the reference), moved to x, rates evaluated."""
    cfg = hydrosph.load_config(base_config(terms))
    sim = Simulation(cfg, bodies=[hydrosph.Body("b", "solid", x0, rho=rho)])
    sim.store.arrays["x"][...] = x
    sim.evaluate()
    return sim


def tensor(A, name):
    return A[name].reshape(-1, 2, 2)


def test_total_lagrangian_matches_naive_reference():
    x0, rng = block(seed=31)
    x = x0 + rng.normal(0, 0.03 * DX, x0.shape) + 0.02 * x0 @ np.array([[1.0, 0.3], [-0.2, 0.5]])
    sim = deformed(x0, x)
    A = sim.store.arrays
    B, F, P, a = naive.total_lagrangian(x0, x, A["m"], A["rho0"], A["c0"], A["G"], H)
    np.testing.assert_allclose(tensor(A, "B0"), B, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(tensor(A, "F"), F, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(tensor(A, "PK1"), P, rtol=1e-9, atol=1e-9 * abs(P).max())
    np.testing.assert_allclose(A["a"], a, rtol=1e-9, atol=1e-9 * abs(a).max())


@pytest.mark.parametrize("theta", [0.0, 0.6])
def test_linear_deformation_is_exact_at_every_particle(theta):
    """x = R M X + c: F = R M everywhere, the free surface included (the initial-configuration
    correction), where the updated-Lagrangian solid has truncated kernels."""
    x0, _ = block(seed=32)
    R = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
    M = np.array([[1.03, 0.02], [-0.01, 0.98]])
    x = x0 @ (R @ M).T + np.array([0.3, -0.1])
    sim = deformed(x0, x)
    np.testing.assert_allclose(tensor(sim.store.arrays, "F"), np.broadcast_to(R @ M, (len(x0), 2, 2)),
                               atol=1e-12)


def test_rigid_motion_has_no_stress_and_total_momentum_is_conserved():
    x0, rng = block(seed=33)
    R = np.array([[np.cos(1.1), -np.sin(1.1)], [np.sin(1.1), np.cos(1.1)]])
    sim = deformed(x0, x0 @ R.T + 0.5)
    A = sim.store.arrays
    assert np.abs(A["PK1"]).max() < 1e-9 * 1e6 and np.abs(A["a"]).max() < 1e-6
    x = x0 + rng.normal(0, 0.05 * DX, x0.shape)
    A = deformed(x0, x).store.arrays
    force = A["m"][:, None] * A["a"]
    assert np.abs(force).max() > 0
    assert np.abs(force.sum(axis=0)).max() < 1e-12 * np.abs(force).sum()


def test_total_lagrangian_needs_a_known_kernel():
    from hydrosph.errors import ConfigError
    from hydrosph.plugins.total_lagrangian import TotalLagrangian
    from hydrosph.terms import PlanContext

    class Odd:
        type, support = "my_kernel", 2.0

    with pytest.raises(ConfigError, match="kernel 'my_kernel' is not supported"):
        TotalLagrangian.constants(TotalLagrangian.Params(), PlanContext(DX, H, Odd(), {}, []))


def test_uniform_deformation_gives_the_saint_venant_kirchhoff_stress():
    """P = F S(E) with the material's lambda = K - 2G/3 and mu = G, at every particle."""
    x0, _ = block(seed=34)
    M = np.array([[1.02, 0.01], [0.015, 0.97]])
    A = deformed(x0, x0 @ M.T).store.arrays
    K, G = A["rho0"][0] * A["c0"][0] ** 2, A["G"][0]
    E = 0.5 * (M.T @ M - np.eye(2))
    P = M @ ((K - 2 * G / 3) * np.trace(E) * np.eye(2) + 2 * G * E)
    np.testing.assert_allclose(tensor(A, "PK1"), np.broadcast_to(P, (len(x0), 2, 2)),
                               rtol=1e-9, atol=1e-9 * abs(P).max())


def test_force_is_minus_the_gradient_of_the_strain_energy():
    """m_i a_i = -dU/dx_i with U = sum_i V_i W(E_i) (SVK energy density), by finite differences:
    checks the sign and the P_i B_i + P_j B_j form against physics, not against itself."""
    x0, rng = block(seed=35, n=8)
    x = x0 + rng.normal(0, 0.02 * DX, x0.shape)
    sim = deformed(x0, x)
    A = sim.store.arrays
    K, G, V = A["rho0"][0] * A["c0"][0] ** 2, A["G"][0], A["m"] / A["rho0"]
    lam = K - 2 * G / 3

    def energy(xx):
        A["x"][...] = xx
        sim.evaluate()
        F = tensor(A, "F")
        E = 0.5 * (np.einsum("iba,ibc->iac", F, F) - np.eye(2))
        tr = np.trace(E, axis1=1, axis2=2)
        return float((V * (0.5 * lam * tr**2 + G * (E**2).sum(axis=(1, 2)))).sum())

    force = A["m"][:, None] * A["a"].copy()
    eps = 1e-6 * DX
    for k in (0, 27, 63):
        for d in (0, 1):
            xp, xm = x.copy(), x.copy()
            xp[k, d] += eps
            xm[k, d] -= eps
            fd = -(energy(xp) - energy(xm)) / (2 * eps)
            assert fd == pytest.approx(force[k, d], rel=1e-5, abs=1e-8 * np.abs(force).max())


def test_third_term_of_a_pass_keeps_its_row_restriction():
    """Regression: with strain_rate, total_lagrangian_stress and wall_pressure in one boundary
    pass, the third term's row flag was overwritten by the squared distance inside the neighbour
    loop, so wall_pressure also wrote p on the water."""
    rng = np.random.default_rng(36)
    g = np.arange(10) * DX
    X, Y = np.meshgrid(g, g)
    x = np.column_stack([X.ravel(), Y.ravel()]) + rng.uniform(-0.2, 0.2, (100, 2)) * DX
    layer = np.digitize(x[:, 1], [2.5 * DX, 5.5 * DX])      # 0 wall, 1 solid, 2 water
    rho = 1000.0 * (1 + 0.02 * rng.uniform(-1, 1, 100))
    materials = {"water": {"type": "fluid", "density": 1000.0, "sound_speed": 40.0,
                           "viscosity": 1e-3},
                 "wall": {"type": "wall", "density": 1000.0, "sound_speed": 40.0},
                 "rubber": {"type": "elastic_solid", "density": 1000.0, "sound_speed": 60.0,
                            "shear_modulus": 1e6}}
    bodies = [hydrosph.Body("w", "water", x[layer == 2], rho=rho[layer == 2]),
              hydrosph.Body("s", "rubber", x[layer == 1]),
              hydrosph.Body("t", "wall", x[layer == 0], fixed=np.ones((layer == 0).sum(), bool))]
    cfg = hydrosph.load_config(base_config(
        {"eos": {}, "viscosity": {}, "wall_pressure": {}, "total_lagrangian": {}},
        materials=materials))
    sim = Simulation(cfg, bodies=bodies)
    boundary = [c.pass_ for c in sim.passes if c.stage == "boundary"][0]
    assert [t.name for t in boundary.terms][2] == "wall_pressure"
    sim.evaluate()
    A = sim.store.arrays
    water = A["phase"] == FLUID
    np.testing.assert_array_equal(A["p"][water], 40.0**2 * (A["rho"][water] - 1000.0))
    assert np.all(A["wall_weight"][water] == 0.0)


def hourglass_sim(x0, x, alpha):
    return deformed(x0, x, terms=dict(TERMS, total_lagrangian={"hourglass": alpha})).store.arrays


def test_hourglass_control_matches_naive_reference_and_conserves_momentum():
    x0, rng = block(seed=41)
    x = x0 + rng.normal(0, 0.04 * DX, x0.shape) + 0.02 * x0 @ np.array([[1.0, 0.3], [-0.2, 0.5]])
    A = hourglass_sim(x0, x, 30.0)
    _, _, _, a = naive.total_lagrangian(x0, x, A["m"], A["rho0"], A["c0"], A["G"], H,
                                        hourglass=30.0)
    np.testing.assert_allclose(A["a"], a, rtol=1e-9, atol=1e-9 * abs(a).max())
    _, _, _, a0 = naive.total_lagrangian(x0, x, A["m"], A["rho0"], A["c0"], A["G"], H)
    assert np.abs(a - a0).max() > 0.05 * np.abs(a0).max()      # the control does act here
    force = A["m"][:, None] * A["a"]
    assert np.abs(force.sum(axis=0)).max() < 1e-12 * np.abs(force).sum()


@pytest.mark.parametrize("theta", [0.0, 0.7])
def test_hourglass_control_is_silent_for_affine_motion(theta):
    """F reproduces every affine motion exactly, so the misfit (F_i + F_j) X_ij - 2 x_ij and the
    hourglass force vanish: only non-affine (zero-energy) patterns are resisted."""
    x0, _ = block(seed=42)
    R = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
    x = x0 @ (R @ np.array([[1.02, 0.03], [0.0, 0.97]])).T + 0.2
    with_hg, without = hourglass_sim(x0, x, 30.0), hourglass_sim(x0, x, 0.0)
    np.testing.assert_allclose(with_hg["a"], without["a"], atol=1e-9 * np.abs(without["a"]).max())


def test_hourglass_control_resists_a_zero_energy_mode():
    """A checkerboard displacement on a lattice leaves the corrected F nearly unchanged (the
    zero-energy mode of collocated SPH); the hourglass force pushes every particle back."""
    x0, _ = block(seed=43, jitter=0.0)
    ij = np.rint(x0 / DX).astype(int)
    u = 0.01 * DX * np.where((ij.sum(axis=1) % 2) == 0, 1.0, -1.0)[:, None] * np.array([1.0, 0.0])
    inner = np.all((ij >= 3) & (ij <= 8), axis=1)
    without, with_hg = hourglass_sim(x0, x0 + u, 0.0), hourglass_sim(x0, x0 + u, 30.0)
    np.testing.assert_allclose(tensor(without, "F")[inner], np.broadcast_to(np.eye(2), (inner.sum(), 2, 2)),
                               atol=1e-12)                            # zero energy: F = I
    work = lambda A: float((A["a"][inner] * u[inner]).sum())       # restoring: negative
    assert work(with_hg) < 0.0
    assert abs(work(without)) < 1e-3 * abs(work(with_hg))


@pytest.mark.parametrize("structure", ["plate", "gate"])
def test_default_hourglass_control_gives_the_continuum_bending_frequency(structure):
    """The paper's plate (nu = 0, 6 particles across) and gate (nu = 0.4, 5 across), free-free
    in their first bending mode: the total-Lagrangian solid with the default hourglass control
    vibrates within 2 % (in stiffness) of a plane-strain finite-element continuum; without the
    control it is 20-27 % too soft (docs/validation.md)."""
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "docs" / "validation"))
    import cantilever
    import plate_fem
    s = cantilever.STRUCTURES[structure]
    continuum = plate_fem.stiffness_ratio(s, elements=(3, 20))
    theory, period = cantilever.free_free(s, s.dx_full, 0.0, 1, "tl")    # the term's default
    ratio = (theory / period) ** 2
    assert abs(ratio / continuum - 1.0) < 0.02, (ratio, continuum)
    theory, period = cantilever.free_free(s, s.dx_full, 0.0, 1, "tl", hourglass=0.0)
    assert (theory / period) ** 2 < 0.85 * continuum
