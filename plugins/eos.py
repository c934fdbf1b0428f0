"""Linear (artificial-compressibility) equation of state, Eq 8: p = c0^2 (rho - rho0).

c0 comes from the material: sqrt(K / rho0) for solids, sqrt(zeta / rho0) for fluids.
"""

import numba

from hydrosph.pluginmanager import hookimpl
from hydrosph.terms import ParticleTerm, TermParams


@numba.njit(inline="always")
def _particle(i, f, c):
    c0 = f.c0[i]
    return (c0 * c0 * (f.rho[i] - f.rho0[i]),)  # (Eq 8)


class LinearEOS(ParticleTerm):
    """Pressure from density, p = c0^2 (rho - rho0) (Eq 8)."""

    name = "eos"
    stage = "state"
    equations = "Eq 8"
    reads = ("rho", "rho0", "c0")
    writes = ("p",)
    Params = TermParams
    particle = staticmethod(_particle)


@hookimpl
def hydrosph_register_terms(registry):
    registry.add_term(LinearEOS)
