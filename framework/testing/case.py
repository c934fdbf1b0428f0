"""The tiny test case: a jittered lattice with random state, its config, one evaluation.

Everything here builds inputs for the engine and for the naive references of
:mod:`hydrosph.testing.naive`; nothing here is physics.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..runs.particles import Body
from . import naive

#: Particle spacing of the tiny case and of :func:`base_config` [m].
DX = 0.01
#: Smoothing length over spacing of :func:`base_config` (cubic spline, h = 1.3 dx).
H_FACTOR = 1.3

#: Gradient modes :meth:`TinyCase.pairs` accepts (``True`` means ``"corrected"``).
GRADIENTS = ("plain", "corrected", "symmetric")


class Pairs(NamedTuple):
    """Naive all-pairs geometry of a :class:`TinyCase` (self pairs zeroed).

    Attributes
    ----------
    xij : ndarray, shape (n, n, 2)
        ``x_i - x_j``.
    r : ndarray, shape (n, n)
        ``|x_ij|``.
    w : ndarray, shape (n, n)
        ``W(r_ij, h)`` of the cubic spline, zero on the diagonal.
    g : ndarray, shape (n, n, 2)
        ``grad_i W_ij``: plain, or KGC-corrected as requested.
    """

    xij: np.ndarray
    r: np.ndarray
    w: np.ndarray
    g: np.ndarray


@dataclass
class TinyCase:
    """A small particle set in stable particle-id order (the order of ``bodies``).

    Attributes
    ----------
    bodies : list of hydrosph.Body
        One body ``"a"`` of material ``"solid"``, or ``"a"`` (``"solid"``) and ``"b"``
        (``"soft"``), the materials of :func:`base_config`; with ``fluid=True`` the last body
        is of material ``"water"`` (phase fluid) instead.
    x, v : ndarray, shape (n, 2)
        Positions [m] and velocities [m s-1].
    rho : ndarray, shape (n,)
        Densities [kg m-3].
    tau : ndarray, shape (n, 3)
        Deviatoric stress (xx, xy, yy) [Pa]; the bodies do not carry it, pass it to
        :func:`evaluate` (``check_term`` always does).
    m : ndarray, shape (n,)
        Masses, ``rho dx**2`` (what the engine gives a body with ``rho`` and no ``volume``).
    dx, h : float
        Spacing and smoothing length [m] (h = 1.3 dx, as in :func:`base_config`).
    """

    bodies: list
    x: np.ndarray
    v: np.ndarray
    rho: np.ndarray
    tau: np.ndarray
    m: np.ndarray
    dx: float
    h: float

    @property
    def n(self) -> int:
        """Number of particles."""
        return len(self.x)

    @property
    def material(self) -> np.ndarray:
        """Material name of every particle, in particle-id order (``case.material == "water"``
        selects the fluid of a ``fluid=True`` case)."""
        return np.array([b.material for b in self.bodies for _ in range(len(b.x))])

    def pairs(self, kgc: bool | str = False, min_det: float = 0.7) -> Pairs:
        """The naive all-pairs geometry ``(xij, r, w, g)``.

        Parameters
        ----------
        kgc : bool or {"plain", "corrected", "symmetric"}
            Kernel gradient ``g``: False or ``"plain"`` = uncorrected; True or ``"corrected"``
            = ``L_i grad_i W_ij`` (Eq 15); ``"symmetric"`` = ``(L_i + L_j)/2 grad_i W_ij``.
        min_det : float
            Determinant below which ``L_i`` falls back to the identity (the ``kgc`` term's
            ``min_determinant``, default 0.7).

        Returns
        -------
        Pairs
        """
        mode = {True: "corrected", False: "plain"}.get(kgc, kgc)
        if mode not in GRADIENTS:
            raise ValueError(f"kgc must be True, False or one of {', '.join(GRADIENTS)}; "
                             f"got {kgc!r}")
        xij, r, w, g = naive.pairs(self.x, self.h)
        if mode != "plain":
            L = naive.kgc_matrix(self.x, self.m, self.rho, self.h, min_det=min_det)
            g = naive.corrected(g, L) if mode == "corrected" else naive.symmetric(g, L)
        return Pairs(xij, r, w, g)


def tiny_case(n_side: int = 14, seed: int = 0, jitter: float = 0.3,
              two_bodies: bool = False, fluid: bool = False) -> TinyCase:
    """A jittered ``n_side`` x ``n_side`` lattice with random velocity, density and stress.

    Parameters
    ----------
    n_side : int
        Particles per side (spacing :data:`DX`).
    seed : int
        Seed of ``numpy.random.default_rng``; the same seed gives the same case.
    jitter : float
        Uniform random displacement of each lattice site, in units of dx (each component).
    two_bodies : bool
        Split the block at mid-width into body ``"a"`` (material ``"solid"``, left) and body
        ``"b"`` (material ``"soft"``, right); the arrays follow that order.
    fluid : bool
        Make the last body (``"b"`` with ``two_bodies``, else the single ``"a"``) of material
        ``"water"``, the fluid of :func:`base_config`, to check a fluid term (``on: [fluid]``,
        a fluid branch of a body). The random state is the same as without it.

    Returns
    -------
    TinyCase
        v ~ N(0, 1) m/s, rho = 1000 (1 +- 5 %) kg/m3, tau ~ N(0, 1e4) Pa per component.
    """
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
        order = np.concatenate([np.flatnonzero(left), np.flatnonzero(~left)])
        x, v, rho, tau = x[order], v[order], rho[order], tau[order]
        na = int(left.sum())
        bodies = [Body("a", "solid", x[:na].copy(), v[:na].copy(), rho=rho[:na].copy()),
                  Body("b", "water" if fluid else "soft", x[na:].copy(), v[na:].copy(),
                       rho=rho[na:].copy())]
    else:
        bodies = [Body("a", "water" if fluid else "solid", x.copy(), v.copy(), rho=rho.copy())]
    return TinyCase(bodies, x, v, rho, tau, rho * DX**2, DX, H_FACTOR * DX)


def base_config(terms: dict, **extra) -> dict:
    """The config dict of the tiny case, with exactly the given terms.

    Parameters
    ----------
    terms : dict
        ``{term name: params dict}``, as under ``terms:`` in YAML.
    **extra
        Top-level keys to add or replace, whole: ``materials=...`` replaces all three
        materials (keep the ones the bodies use), ``neighbours={"pairs": "gather"}``,
        ``probes=...``; nothing is merged below the top level.

    Returns
    -------
    dict
        dx = :data:`DX`; materials ``"solid"`` (elastic, rho0 1000, G 1e6 Pa, c0 50 m/s),
        ``"soft"`` (elastic, rho0 800, G 2e5 Pa, c0 30 m/s) and ``"water"`` (fluid, rho0 1000,
        c0 40 m/s, mu 1e-3 Pa s; the bodies of ``tiny_case(fluid=True)``); cubic spline,
        h = 1.3 dx; no case (pass bodies). Feed it to :func:`hydrosph.load_config`.

    Examples
    --------
    >>> cfg = base_config({"eos": {}}, neighbours={"pairs": "gather"})
    >>> sorted(cfg["materials"]), cfg["neighbours"]
    (['soft', 'solid', 'water'], {'pairs': 'gather'})
    """
    cfg = {
        "dx": DX,
        "materials": {
            "solid": {"type": "elastic_solid", "density": 1000.0, "shear_modulus": 1e6,
                      "sound_speed": 50.0},
            "soft": {"type": "elastic_solid", "density": 800.0, "shear_modulus": 2e5,
                     "sound_speed": 30.0},
            "water": {"type": "fluid", "density": 1000.0, "sound_speed": 40.0,
                      "viscosity": 1e-3},
        },
        "kernel": {"type": "cubic_spline", "h_factor": H_FACTOR},
        "time": {"dt": 1e-5, "t_end": 1e-4},
        "output": {"every": 1e-4},
        "terms": terms,
    }
    cfg.update(extra)
    return cfg


def evaluate(terms: dict, bodies, tau=None, registry=None, plugin_manager=None, **extra):
    """Build a simulation with exactly these terms, set tau, evaluate the rates once.

    Parameters
    ----------
    terms : dict
        ``{term name: params dict}`` (see :func:`base_config`).
    bodies : list of hydrosph.Body
        The particles (e.g. ``tiny_case().bodies``).
    tau : ndarray, shape (n, 3), optional
        Deviatoric stress in particle-id order; default: the engine's initial value (zero).
    registry, plugin_manager : optional
        From :func:`hydrosph.pluginmanager.make_plugin_manager` / ``build_registry``;
        default: the process-wide registry (built-ins and installed entry points).
    **extra
        Top-level config keys, passed to :func:`base_config`.

    Returns
    -------
    hydrosph.Simulation
        Read results with ``sim.store.by_id(name)`` (particle-id order).
    """
    from ..config import load_config
    from ..runs.simulation import Simulation

    cfg = load_config(base_config(terms, **extra), registry=registry)
    sim = Simulation(cfg, bodies=bodies, registry=registry, plugin_manager=plugin_manager)
    if tau is not None:
        sim.store.arrays["tau"][...] = np.asarray(tau)[sim.store.pid]  # rows hold ids pid
    sim.evaluate()
    return sim
