"""Every pair/particle term against the naive O(N^2) NumPy reference on disordered particles."""

import numpy as np
import pytest

from hydrosph.plugins.kernels import CubicSpline
from hydrosph.testing import DX, H_FACTOR, check_term, evaluate, naive, tiny_case

H = H_FACTOR * DX
C0 = 50.0
RHO0 = 1000.0


def setup(kgc, tau_on=True, seed=1):
    """kgc: False / True (= "corrected") / "plain" / "corrected" / "symmetric" gradient."""
    case = tiny_case(seed=seed)
    _, r, w, g = case.pairs(kgc)
    return case.bodies, case.x, case.v, case.rho, (case.tau if tau_on else None), case.m, w, g


def terms(*names, kgc=False, **params):
    """Enable terms; kgc=True adds the corrector, a mode string also sets each term's gradient."""
    out = {n: {"enabled": True, **params.get(n, {})} for n in names}
    if kgc:
        out["kgc"] = {"enabled": True}
    if isinstance(kgc, str):
        for n in names:
            if n not in ("eos", "jaumann"):
                out[n]["gradient"] = kgc
    return out


FORCE_MODES = [False, "plain", "corrected", "symmetric"]


@pytest.mark.parametrize("kgc", [False, True])
def test_continuity(kgc):
    check_term("continuity", lambda c, p: {"drho": naive.continuity(c.x, c.v, c.m, p.g)},
               kgc=kgc, case=tiny_case(seed=1), rtol=1e-10)


@pytest.mark.parametrize("kgc", FORCE_MODES)
def test_momentum(kgc):
    case = tiny_case(seed=1)
    p = C0**2 * (case.rho - RHO0)
    res = check_term("momentum",
                     lambda c, pairs: {"a": naive.momentum(p, c.tau, c.rho, c.m, pairs.g)},
                     with_terms={"eos": {}}, kgc=kgc, case=case, rtol=1e-9,
                     conserves_momentum=kgc != "corrected")
    np.testing.assert_allclose(res.simulation.store.by_id("p"), p, rtol=1e-12)


@pytest.mark.parametrize("kgc", FORCE_MODES)
def test_artificial_viscosity(kgc):
    def reference(c, pairs):
        return {"a": naive.artificial_viscosity(c.x, c.v, c.rho, np.full(c.n, C0), c.m, c.h,
                                                pairs.g, 0.7, 1.3)}

    check_term("artificial_viscosity", reference, params={"alpha": 0.7, "beta": 1.3}, kgc=kgc,
               case=tiny_case(seed=1), rtol=1e-9, conserves_momentum=kgc != "corrected")


@pytest.mark.parametrize("kgc", FORCE_MODES)
def test_artificial_stress(kgc):
    bodies, x, v, rho, tau, m, w, g = setup(kgc)
    sim = evaluate(terms("eos", "artificial_stress", kgc=kgc,
                         artificial_stress={"e": 0.3, "q": 4.0}), bodies, tau=tau)
    p = C0**2 * (rho - RHO0)
    R = naive.artificial_stress_tensor(p, tau, rho, 0.3)
    np.testing.assert_allclose(sim.store.arrays["R"], R, rtol=1e-9, atol=1e-12 * abs(R).max())
    assert (R != 0).any()
    wdx = CubicSpline.w(DX, H)
    ref = naive.artificial_stress(R, m, w, g, wdx, 4.0)
    np.testing.assert_allclose(sim.store.arrays["a"], ref, rtol=1e-8, atol=1e-9 * abs(ref).max())


@pytest.mark.parametrize("kgc", [False, True])
def test_velocity_gradient_and_jaumann(kgc):
    bodies, x, v, rho, tau, m, w, g = setup(kgc)
    sim = evaluate(terms("velocity_gradient", "jaumann", kgc=kgc), bodies, tau=tau)
    gv = naive.velocity_gradient(v, m, rho, g)
    np.testing.assert_allclose(sim.store.arrays["grad_v"], gv, rtol=1e-9, atol=1e-9 * abs(gv).max())
    ref = naive.jaumann(gv, tau, np.full(len(x), 1e6))
    np.testing.assert_allclose(sim.store.arrays["dtau"], ref, rtol=1e-8, atol=1e-9 * abs(ref).max())


def test_kgc_matrix():
    bodies, x, v, rho, tau, m, w, g = setup(False)
    sim = evaluate(terms("continuity", kgc=True), bodies)
    L = naive.kgc_matrix(x, m, rho, H)
    np.testing.assert_allclose(sim.store.arrays["L"], L.reshape(-1, 4), rtol=1e-9, atol=1e-12)


def test_between_restricts_pairs_to_selected_bodies():
    case = tiny_case(seed=5, two_bodies=True)
    na = case.bodies[0].n
    mask = np.zeros((case.n, case.n))
    mask[:na, na:] = mask[na:, :na] = 1
    res = check_term(  # body a - material soft
        "continuity", lambda c, p: {"drho": naive.continuity(c.x, c.v, c.m, p.g * mask[..., None])},
        params={"between": [["a", "soft"]], "interface_correction": False}, case=case, rtol=1e-10)
    assert (res.simulation.store.by_id("drho")[:na] != 0).any()


def _two_materials(rho_b):
    case = tiny_case(seed=6, two_bodies=True)
    bodies, x, v, rho = case.bodies, case.x, case.v, case.rho
    nb = bodies[1].n
    rho = rho.copy()
    rho[-nb:] = rho_b * (1 + 0.02 * np.sin(np.arange(nb)))
    bodies[1].rho = rho[-nb:]
    return bodies, x, v, rho


def test_interface_density_ratio_eq31():
    bodies, x, v, rho = _two_materials(800.0)
    m = rho * DX**2
    _, r, w, g = naive.pairs(x, H)
    sim = evaluate({"continuity": {}}, bodies)
    mat = np.repeat([0, 1], [bodies[0].n, bodies[1].n])
    ratio = np.where(mat[:, None] != mat[None, :], rho[:, None] / rho[None, :], 1.0)
    vij = v[:, None, :] - v[None, :, :]
    ref = np.einsum("j,ijk,ijk,ij->i", m, vij, g, ratio)  # Eq 31
    np.testing.assert_allclose(sim.store.arrays["drho"], ref, rtol=1e-10, atol=1e-10 * abs(ref).max())
    plain = evaluate({"continuity": {"interface_correction": False}}, bodies).store.arrays["drho"]
    assert np.abs(plain - ref).max() > 1e-3 * np.abs(ref).max()  # the correction matters


def test_eq31_reduces_to_eq11_for_equal_densities():
    bodies, x, v, rho = _two_materials(1000.0)
    for b in bodies:
        b.rho = np.full(b.n, 1000.0)
    a = evaluate({"continuity": {}}, bodies).store.arrays["drho"]
    b = evaluate({"continuity": {"interface_correction": False}}, bodies).store.arrays["drho"]
    np.testing.assert_array_equal(a, b)


def test_gravity_adds_g():
    case = tiny_case(seed=8)
    bodies, x = case.bodies, case.x
    sim = evaluate({"gravity": {"gx": 0.5, "gy": -9.81}}, bodies)
    np.testing.assert_array_equal(sim.store.arrays["a"], np.tile([0.5, -9.81], (len(x), 1)))


def test_repulsion_matches_naive_and_forces_are_equal_and_opposite():
    bodies, x, v, rho = _two_materials(800.0)
    # squeeze the second body into the first so that many pairs are closer than dx
    shift = np.array([-0.35 * DX, 0.1 * DX])
    bodies[1].x = bodies[1].x + shift
    x = np.concatenate([bodies[0].x, bodies[1].x])
    na = bodies[0].n
    # material "solid" (body a; both bodies are of phase solid, so plain "solid" is ambiguous)
    sim = evaluate({"repulsion": {"between": [["material:solid", "soft"]]}}, bodies)
    m = sim.store.arrays["m"]
    c0 = sim.store.arrays["c0"]
    mask = np.zeros((len(x), len(x)), bool)
    mask[:na, na:] = mask[na:, :na] = True
    ref = naive.repulsion(x, c0, m, H, DX, between=mask)
    a = sim.store.arrays["a"]
    assert np.abs(ref).max() > 0
    np.testing.assert_allclose(a, ref, rtol=1e-10, atol=1e-12 * np.abs(ref).max())
    on_a = (m[:na, None] * a[:na]).sum(axis=0)   # force on body a from body b
    on_b = (m[na:, None] * a[na:]).sum(axis=0)   # force on body b from body a
    scale = (m[:, None] * np.abs(a)).sum(axis=0)
    assert np.all(np.abs(on_a + on_b) < 1e-13 * scale)
    assert np.all(np.abs(on_a) > 1e-3 * scale)


def test_xsph():
    bodies, x, v, rho, tau, m, w, g = setup(False)
    sim = evaluate({"xsph": {"eps": 0.5}}, bodies)
    ref = naive.xsph(v, m, rho, w, 0.5)
    np.testing.assert_allclose(sim.store.arrays["v_extra"], ref, rtol=1e-10, atol=1e-12 * abs(ref).max())
