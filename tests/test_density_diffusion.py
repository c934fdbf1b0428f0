"""Density diffusion (delta-SPH, Fourtakas et al. 2019 hydrostatic correction): the term against
a naive reference, what it conserves, hydrostatic consistency on a lattice and in the tank."""

from pathlib import Path

import numpy as np
import pytest

import hydrosph
from hydrosph.testing import DX, check_term, evaluate, naive, tiny_case

ROOT = Path(__file__).resolve().parents[1]
C0 = 50.0
WATER = {"materials": {"solid": {"type": "fluid", "density": 1000.0, "sound_speed": C0},
                       "soft": {"type": "fluid", "density": 1000.0, "sound_speed": C0}}}
G = (0.7, -9.81)


def reference(c, pairs, delta=0.1, hydrostatic=True, g=G):
    """Naive O(n^2) delta-SPH density rate on the tiny case."""
    xij = c.x[:, None, :] - c.x[None, :, :]
    r2 = (xij ** 2).sum(axis=2)
    np.fill_diagonal(r2, np.inf)
    psi = c.rho[None, :] - c.rho[:, None]
    if hydrostatic:
        psi = psi + 1000.0 * (g[0] * xij[..., 0] + g[1] * xij[..., 1]) / C0 ** 2
    xg = -(xij * pairs.g).sum(axis=2)
    vol = c.m / c.rho
    return {"drho": (2 * delta * c.h * C0 * psi * xg / r2 * vol[None, :]).sum(axis=1)}


@pytest.mark.parametrize("hydrostatic", [True, False])
def test_density_diffusion_matches_the_naive_sum(hydrostatic):
    check_term("density_diffusion", lambda c, p: reference(c, p, 0.13, hydrostatic),
               params={"delta": 0.13, "hydrostatic": hydrostatic},
               with_terms={"gravity": {"gx": G[0], "gy": G[1]}}, case=tiny_case(seed=5),
               config=WATER, rtol=1e-10)


def test_without_gravity_both_forms_are_the_same():
    case = tiny_case(seed=6)
    a = evaluate({"density_diffusion": {}}, case.bodies, **WATER).store.by_id("drho")
    b = evaluate({"density_diffusion": {"hydrostatic": False}}, case.bodies,
                 **WATER).store.by_id("drho")
    assert np.abs(a).max() > 0 and np.array_equal(a, b)


def test_it_redistributes_density_and_creates_none():
    """sum_i V_i drho_i = 0: antisymmetric in i <-> j with the volumes as weights."""
    case = tiny_case(seed=7)
    sim = evaluate({"density_diffusion": {}, "gravity": {"gx": G[0], "gy": G[1]}},
                   case.bodies, **WATER)
    A = sim.store.arrays
    vol = A["m"] / A["rho"]
    scale = (vol * np.abs(A["drho"])).sum()
    assert scale > 0 and abs((vol * A["drho"]).sum()) < 1e-13 * scale


def test_a_hydrostatic_density_gets_no_diffusion():
    """rho = rho0 (1 + g depth / c0^2) on a lattice with a free top and truncated kernels: the
    hydrostatic form gives zero (to round-off), the plain form does not."""
    case = tiny_case(seed=8, jitter=0.0)
    b = case.bodies[0]
    depth = b.x[:, 1].max() - b.x[:, 1]
    b.rho = 1000.0 * (1 + 9.81 * depth / C0 ** 2)
    out = {}
    for hydro in (True, False):
        sim = evaluate({"density_diffusion": {"hydrostatic": hydro},
                        "gravity": {"gx": 0.0, "gy": -9.81}}, [b], **WATER)
        out[hydro] = np.abs(sim.store.arrays["drho"]).max()
    assert out[True] < 1e-9 * out[False] and out[False] > 0
