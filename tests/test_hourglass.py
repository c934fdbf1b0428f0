"""Hourglass control of the paper's (updated-Lagrangian) solid, term hourglass_control (beyond
the paper): the total-Lagrangian control's force on top of Eq 5-7/12, checked against the naive
reference, for momentum, for silence under affine motion and for resisting the zero-energy mode;
and the clamped cantilever that shows why it exists (docs/validation.md)."""

import sys
from pathlib import Path

import numpy as np
import pytest

import hydrosph
from hydrosph.errors import PlanError
from hydrosph.simulation import Simulation
from hydrosph.testing import DX, H_FACTOR, base_config, naive

H = H_FACTOR * DX
UL = {"eos": {}, "continuity": {}, "kgc": {}, "velocity_gradient": {}, "jaumann": {},
      "momentum": {}}


def lattice(jitter=0.0, seed=51, n=12):
    rng = np.random.default_rng(seed)
    g = np.arange(n) * DX
    X, Y = np.meshgrid(g, g)
    return np.column_stack([X.ravel(), Y.ravel()]) + rng.uniform(-jitter, jitter, (n * n, 2)) * DX, rng


def rates(x0, x, alpha=None, v=None):
    """The UL solid's rates at positions x (reference x0), with the control at alpha (None: off)."""
    terms = dict(UL) if alpha is None else dict(UL, hourglass_control={"hourglass": alpha})
    sim = Simulation(hydrosph.load_config(base_config(terms)),
                     bodies=[hydrosph.Body("b", "solid", x0, v)])
    sim.store.arrays["x"][...] = x
    sim.evaluate()
    return sim.store.arrays


def test_control_is_the_total_lagrangian_one_and_conserves_momentum():
    x0, rng = lattice(jitter=0.25)
    x = x0 + rng.normal(0, 0.04 * DX, x0.shape) + 0.02 * x0 @ np.array([[1.0, 0.3], [-0.2, 0.5]])
    on, off = rates(x0, x, 30.0), rates(x0, x)
    _, _, _, a_hg = naive.total_lagrangian(x0, x, on["m"], on["rho0"], on["c0"], on["G"], H,
                                           hourglass=30.0)
    _, _, _, a_tl = naive.total_lagrangian(x0, x, on["m"], on["rho0"], on["c0"], on["G"], H)
    control = on["a"] - off["a"]
    expected = a_hg - a_tl
    np.testing.assert_allclose(control, expected, rtol=1e-8, atol=1e-8 * np.abs(expected).max())
    assert np.abs(expected).max() > 0.0
    force = on["m"][:, None] * control
    assert np.abs(force.sum(axis=0)).max() < 1e-12 * np.abs(force).sum()


@pytest.mark.parametrize("theta", [0.0, 0.7])
def test_control_is_silent_for_affine_motion(theta):
    x0, rng = lattice(jitter=0.2, seed=52)
    R = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
    x = x0 @ (R @ np.array([[1.02, 0.03], [0.0, 0.97]])).T + 0.2
    noisy = x + rng.normal(0, 0.02 * DX, x.shape)        # the scale of a control that acts
    scale = np.abs(rates(x0, noisy, 30.0)["a"] - rates(x0, noisy)["a"]).max()
    on, off = rates(x0, x, 30.0), rates(x0, x)
    np.testing.assert_allclose(on["a"], off["a"], atol=1e-9 * scale)


def test_control_resists_the_mode_the_velocity_gradient_does_not_see():
    """A velocity alternating from particle to particle has no SPH velocity gradient in the
    interior (so Eq 5-7 build no stress against it); a displacement of that shape is resisted by
    the control alone."""
    x0, _ = lattice()
    ij = np.rint(x0 / DX).astype(int)
    sign = np.where((ij.sum(axis=1) % 2) == 0, 1.0, -1.0)[:, None] * np.array([1.0, 0.0])
    inner = np.all((ij >= 3) & (ij <= 8), axis=1)
    A = rates(x0, x0, v=1e-3 * sign)
    assert np.abs(A["grad_v"][inner]).max() < 1e-12
    u = 0.01 * DX * sign
    on, off = rates(x0, x0 + u, 2.0), rates(x0, x0 + u)
    work = lambda A: float((A["a"][inner] * u[inner]).sum())
    assert work(on) < 0.0 and abs(work(off)) < 1e-3 * abs(work(on))


def test_control_and_the_total_lagrangian_solid_exclude_each_other():
    x0, _ = lattice()
    terms = dict(UL, hourglass_control={}, total_lagrangian={})
    with pytest.raises(PlanError, match="F|B0"):
        Simulation(hydrosph.load_config(base_config(terms)), bodies=[hydrosph.Body("b", "solid", x0)])


def test_clamped_cantilever_paper_solid_is_slow_total_lagrangian_is_not():
    """docs/validation.md, "The clamped cantilever under refinement": the plate of paper 3.3 at 5
    particles across, clamped, in its first mode. The total-Lagrangian solid's period is within
    2 % of the continuum's (1.014 x Euler-Bernoulli); the paper's solid is more than 10 % slow,
    and the hourglass control (alpha = 2) brings it within 5 %."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "docs" / "validation"))
    import cantilever
    s = cantilever.STRUCTURES["plate"]
    dx = s.thickness / 5
    tl = cantilever.vibration(s, dx, 0.0, 1, "tl", periods=1.5)
    ul = cantilever.vibration(s, dx, 0.7, 1, "ul", periods=1.5)
    assert abs(tl["period"] / tl["theory"] / 1.014 - 1.0) < 0.02, tl
    assert ul["period"] / ul["theory"] > 1.10, ul
    ul_hg = cantilever.vibration(s, dx, 0.7, 1, "ul", periods=1.5, control=2.0)
    assert abs(ul_hg["period"] / ul_hg["theory"] / 1.014 - 1.0) < 0.05, ul_hg
