"""Physical properties: KGC consistency, momentum conservation, objectivity."""

import numpy as np
import pytest

from hydrosph.testing import DX, H_FACTOR, evaluate, naive, tiny_case

H = H_FACTOR * DX


def test_kgc_reproduces_linear_gradient_where_plain_sph_does_not():
    case = tiny_case(seed=7, jitter=0.35)
    bodies, x = case.bodies, case.x
    A = np.array([[1.3, -0.4], [0.7, 2.1]])  # v = A x + b: grad v = A everywhere
    v_lin = x @ A.T + np.array([0.2, -0.1])
    bodies[0].v = v_lin
    interior = np.all((x > 2.5 * DX) & (x < 10.5 * DX), axis=1)
    # min_determinant 0.05: correct the free surface too, only corners fall back
    sim = evaluate({"kgc": {"min_determinant": 0.05}, "velocity_gradient": {}}, bodies)
    with_kgc = sim.store.arrays["grad_v"]
    corrected = ~np.all(sim.store.arrays["L"] == [1.0, 0.0, 0.0, 1.0], axis=1)
    plain = evaluate({"velocity_gradient": {}}, bodies).store.arrays["grad_v"]
    err_kgc = np.abs(with_kgc[corrected] - A.ravel()).max()
    err_plain = np.abs(plain[interior] - A.ravel()).max()
    # only corner particles (det below min_determinant) fall back to the plain gradient
    assert corrected.sum() >= len(x) - 8 and corrected[interior].all()
    assert err_kgc < 1e-10  # round-off, at every corrected particle (edges included)
    # the default (0.7) corrects the interior and leaves the free surface on the plain gradient
    L = evaluate({"kgc": {}, "velocity_gradient": {}}, bodies).store.arrays["L"]
    plain_rows = np.all(L == [1.0, 0.0, 0.0, 1.0], axis=1)
    edge = ~np.all((x > 1.5 * DX) & (x < 11.5 * DX), axis=1)
    assert plain_rows[interior].mean() < 0.05 and plain_rows[edge].mean() > 0.5
    assert err_plain > 0.05  # disordered particles: plain SPH is visibly off even inside


def test_kgc_falls_back_to_identity_for_isolated_particles():
    bodies = tiny_case(seed=2).bodies
    import hydrosph

    lone = hydrosph.Body("lone", "solid", np.array([[5.0, 5.0]]))
    sim = evaluate({"kgc": {}, "continuity": {}}, bodies + [lone])
    assert np.array_equal(sim.store.arrays["L"][-1], [1.0, 0.0, 0.0, 1.0])


@pytest.mark.parametrize("seed", [0, 1])
def test_symmetric_terms_conserve_momentum_without_kgc(seed):
    case = tiny_case(seed=seed, two_bodies=True)
    bodies, tau = case.bodies, case.tau
    sim = evaluate({"eos": {}, "momentum": {}, "artificial_viscosity": {},
                    "artificial_stress": {}}, bodies, tau=tau)
    m = sim.store.arrays["m"]
    a = sim.store.arrays["a"]
    total = (m[:, None] * a).sum(axis=0)
    scale = (m[:, None] * np.abs(a)).sum(axis=0)
    assert np.all(np.abs(total) < 1e-13 * scale)
    assert np.all(scale > 0)


def test_symmetric_kgc_gradient_conserves_momentum():
    case = tiny_case(seed=4, two_bodies=True)
    bodies, tau = case.bodies, case.tau
    terms = {"kgc": {}, "eos": {}, "momentum": {"gradient": "symmetric"},
             "artificial_viscosity": {"gradient": "symmetric"},
             "artificial_stress": {"gradient": "symmetric"}}
    sim = evaluate(terms, bodies, tau=tau)
    m, a = sim.store.arrays["m"], sim.store.arrays["a"]
    assert np.all(np.abs((m[:, None] * a).sum(axis=0)) < 1e-13 * (m[:, None] * np.abs(a)).sum(axis=0))
    # while the one-sided corrected gradient (Eq 15 used literally) does not conserve it
    terms = {k: ({"gradient": "corrected"} if k != "kgc" and k != "eos" else {}) for k in terms}
    sim = evaluate(terms, bodies, tau=tau)
    m, a = sim.store.arrays["m"], sim.store.arrays["a"]
    assert np.any(np.abs((m[:, None] * a).sum(axis=0)) > 1e-6 * (m[:, None] * np.abs(a)).sum(axis=0))


def test_rigid_rotation_creates_no_deviatoric_stress():
    case = tiny_case(seed=3)
    bodies, x = case.bodies, case.x
    omega = 40.0
    c = x.mean(axis=0)
    bodies[0].v = omega * np.column_stack([-(x[:, 1] - c[1]), x[:, 0] - c[0]])
    sim = evaluate({"kgc": {"min_determinant": 0.05}, "velocity_gradient": {}, "jaumann": {}},
                   bodies)
    corrected = ~np.all(sim.store.arrays["L"] == [1.0, 0.0, 0.0, 1.0], axis=1)
    assert corrected.sum() >= len(x) - 8
    dtau = sim.store.arrays["dtau"][corrected]
    assert np.abs(dtau).max() < 1e-6 * 2 * 1e6 * omega  # round-off relative to 2 G omega
    # an existing stress is only rotated: d tau/dt = tau W^T + W tau, trace-free change
    sim2 = evaluate({"kgc": {"min_determinant": 0.05}, "velocity_gradient": {}, "jaumann": {}},
                    bodies,
                    tau=np.tile([3e4, 1e4, -2e4], (len(x), 1)))
    d = sim2.store.arrays["dtau"]
    ref = naive.jaumann(np.tile([0.0, -omega, omega, 0.0], (len(x), 1)),
                        np.tile([3e4, 1e4, -2e4], (len(x), 1)), np.full(len(x), 1e6))
    np.testing.assert_allclose(d[corrected], ref[corrected], atol=1e-6 * np.abs(ref).max())
    np.testing.assert_allclose(d[corrected, 0] + d[corrected, 2], 0.0, atol=1e-6 * np.abs(ref).max())


def test_interface_diagnostics_on_a_hand_made_run():
    """Two solid particles one dx apart and a fluid particle; in the second frame the solid pair
    is stretched by 10 % and the fluid particle sits 0.3 dx from the solid."""
    import xarray as xr
    import yaml

    from hydrosph.validation import interface

    dx = 0.01
    cfg = {"materials": {"water": {"type": "fluid", "density": 1000.0, "sound_speed": 40.0},
                         "rubber": {"type": "elastic_solid", "density": 1100.0,
                                    "sound_speed": 60.0, "shear_modulus": 1e6}}}
    pos = np.array([[[0.0, 0.0], [dx, 0.0], [0.0, 3 * dx]],
                    [[0.0, 0.0], [1.1 * dx, 0.0], [1.1 * dx, 0.3 * dx]]])
    rho = np.array([[1100.0, 1100.0, 1000.0], [1100.0, 1100.0, 1002.0]])
    ds = xr.Dataset({"position": (("time", "particle", "space"), pos),
                     "density": (("time", "particle"), rho)},
                    coords={"time": [0.0, 0.5], "material": ("particle", ["rubber", "rubber", "water"])},
                    attrs={"dx": dx, "config": yaml.safe_dump(cfg)})
    m = interface(ds)
    assert m["min_gap"] == pytest.approx(0.3) and m["t_min_gap"] == 0.5
    assert m["inside"] == 1
    assert m["pair_strain"] == pytest.approx(0.1) and m["t_pair_strain"] == 0.5
    assert m["rho_fluid"] == pytest.approx(0.001)          # mean of 0 and 2 per mille
    assert m["rho_interface"] == pytest.approx(0.002)      # only the second frame is within 1.5 dx


def test_pressure_noise_ignores_a_linear_field_and_sees_a_checkerboard():
    """The oscillation measure of `compare`: a plane (even on one-sided stencils, as at a free
    surface) gives zero, a +-1 checkerboard on a lattice gives about 1, collinear stencils NaN."""
    from hydrosph.validation import _pressure_noise

    dx = 0.01
    i, j = np.meshgrid(np.arange(30), np.arange(20), indexing="ij")
    x = np.stack([i.ravel() * dx, j.ravel() * dx], axis=1)
    plane = 1e3 + 5e4 * x[:, 0] - 9.81e3 * x[:, 1]
    noise = _pressure_noise(x, plane, 2.6 * dx)
    assert np.isfinite(noise).all() and np.abs(noise).max() < 1e-8 * 1e3
    checker = plane + np.where((i + j).ravel() % 2 == 0, 1.0, -1.0)
    inner = (i.ravel() > 2) & (i.ravel() < 27) & (j.ravel() > 2) & (j.ravel() < 17)
    assert 0.9 < np.sqrt(np.mean(_pressure_noise(x, checker, 2.6 * dx)[inner] ** 2)) < 1.5
    line = np.stack([np.arange(20) * dx, np.zeros(20)], axis=1)
    assert np.isnan(_pressure_noise(line, line[:, 0], 2.6 * dx)).all()
