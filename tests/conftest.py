"""Shared fixtures: disordered particle sets and a helper that evaluates chosen terms."""

import numpy as np
import pytest

import hydrosph
from hydrosph.pluginmanager import default_registry
from hydrosph.simulation import Simulation

DX = 0.01
H_FACTOR = 1.3


def base_config(terms: dict, **extra) -> dict:
    cfg = {
        "dx": DX,
        "materials": {
            "solid": {"type": "elastic_solid", "density": 1000.0, "shear_modulus": 1e6,
                      "sound_speed": 50.0},
            "soft": {"type": "elastic_solid", "density": 800.0, "shear_modulus": 2e5,
                     "sound_speed": 30.0},
        },
        "kernel": {"type": "cubic_spline", "h_factor": H_FACTOR},
        "time": {"dt": 1e-5, "t_end": 1e-4},
        "output": {"every": 1e-4},
        "terms": terms,
    }
    cfg.update(extra)
    return cfg


def disordered(n_side=14, seed=0, jitter=0.3, two_bodies=False):
    """A jittered lattice block with random velocity, density and stress (plus a second body)."""
    rng = np.random.default_rng(seed)
    g = np.arange(n_side) * DX
    X, Y = np.meshgrid(g, g)
    x = np.column_stack([X.ravel(), Y.ravel()]) + rng.uniform(-jitter, jitter, (n_side**2, 2)) * DX
    n = len(x)
    v = rng.normal(0, 1.0, (n, 2))
    rho = 1000.0 * (1 + 0.05 * rng.uniform(-1, 1, n))
    tau = rng.normal(0, 1e4, (n, 3))
    if two_bodies:
        left = x[:, 0] < 0.5 * (n_side - 1) * DX
        bodies = [hydrosph.Body("a", "solid", x[left], v[left], rho=rho[left]),
                  hydrosph.Body("b", "soft", x[~left], v[~left], rho=rho[~left])]
        order = np.concatenate([np.flatnonzero(left), np.flatnonzero(~left)])
        return bodies, x[order], v[order], rho[order], tau[order]
    return [hydrosph.Body("a", "solid", x, v, rho=rho)], x, v, rho, tau


def evaluate(terms: dict, bodies, tau=None, **extra):
    """Build a simulation with exactly these terms, set tau, evaluate the rates once."""
    cfg = hydrosph.load_config(base_config(terms, **extra))
    sim = Simulation(cfg, bodies=bodies)
    if tau is not None:
        sim.store.arrays["tau"][...] = tau
    sim.evaluate()
    return sim


@pytest.fixture(scope="session")
def registry():
    return default_registry()[1]
