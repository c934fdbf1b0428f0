"""Density diffusion for the water (delta-SPH; not in Liu, Shao & Li 2013), with the hydrostatic
correction of Fourtakas et al. (2019).

Weakly-compressible SPH with the continuity equation (Eq 11) carries high-frequency density
(pressure) noise; the delta-SPH term of Antuono, Colagrossi, Marrone & Molteni (2010, Comput.
Phys. Commun. 181, 532) adds a diffusion of density to Eq 11:

    d rho_i / dt += delta h cbar sum_j psi_ij (x_ji . grad_i W_ij) / |x_ij|^2 * 2 m_j / rho_j

with x_ji = x_j - x_i, cbar = (c0_i + c0_j) / 2 and, in the plain Molteni & Colagrossi (2009)
form, psi_ij = rho_j - rho_i. In still water under gravity that form does not vanish: rho grows
with depth, and where the kernel is truncated (free surface, walls) the diffusion moves mass
down the hydrostatic gradient, so the bottom pressure drifts. Fourtakas, Dominguez, Vacondio &
Rogers (2019, Comput. Fluids 190, 346, Eq 12-13) diffuse only the dynamic part:

    psi_ij = (rho_j - rho_i) - (rho_j^H - rho_i^H),   rho_j^H - rho_i^H = rho0 g . (x_j - x_i) / c0^2

which is exact for the linear equation of state of Eq 8 (p = c0^2 (rho - rho0)): a hydrostatic
density field gets no diffusion at all. g is the gravity of ``terms.gravity`` (zero when it is
not enabled). ``hydrostatic: false`` gives the plain form (for comparison). The term is
antisymmetric in i <-> j weighted by the volumes, so sum_i V_i d rho_i/dt = 0: it redistributes
density, it creates none. delta = 0.1 is the value of Antuono et al. Acts between fluid
particles only (walls keep rho0, and a solid has its own equation of state).
"""

import numba
from pydantic import Field

from hydrosph.pluginmanager import hookimpl
from hydrosph.plugins.gravity import gravity_of
from hydrosph.terms import PairTerm, PlanContext, TermParams


class DensityDiffusionParams(TermParams):
    delta: float = Field(0.1, ge=0.0, le=1.0, description="delta of the delta-SPH term "
                         "(Antuono et al. 2010: 0.1) [1]")
    hydrostatic: bool = Field(True, description="diffuse only the dynamic density rho - "
                              "rho^H (Fourtakas et al. 2019), so still water stays hydrostatic; "
                              "false = plain Molteni-Colagrossi (the bottom pressure drifts)")


@numba.njit(inline="always")
def _pair(i, j, xij, yij, r, w, gx, gy, f, c):
    psi = f.rho[j] - f.rho[i]
    if c.hydrostatic != 0.0:  # rho_j^H - rho_i^H = rho0 g . (x_j - x_i) / c0^2
        psi += f.rho0[i] * (c.gx * xij + c.gy * yij) / (f.c0[i] * f.c0[i])
    cbar = 0.5 * (f.c0[i] + f.c0[j])
    xg = -(xij * gx + yij * gy)  # x_ji . grad_i W_ij  (>= 0)
    return (2.0 * c.delta * c.h * cbar * psi * xg / (r * r) * f.m[j] / f.rho[j],)


class DensityDiffusion(PairTerm):
    """Diffusion of the water's density (delta-SPH), hydrostatic part excluded (Fourtakas 2019)."""

    name = "density_diffusion"
    stage = "interaction"
    equations = "Antuono 2010; Fourtakas 2019 Eq 12-13"
    gradient = "plain"
    reads = ("rho", "rho0", "c0", "m")
    accumulates = ("drho",)
    default_on = ("fluid",)
    default_between = (("fluid", "fluid"),)
    reads_params = ("gravity",)
    Params = DensityDiffusionParams
    pair = staticmethod(_pair)

    @classmethod
    def constants(cls, params, ctx: PlanContext):
        gx, gy = gravity_of(ctx)
        return {"delta": params.delta, "h": ctx.h, "hydrostatic": float(params.hydrostatic),
                "gx": gx, "gy": gy}


@hookimpl
def hydrosph_register_terms(registry):
    registry.add_term(DensityDiffusion)
