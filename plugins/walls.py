"""Wall (ghost/dummy) particle pressure of CD-SBT: the extrapolation of Adami, Hu & Adams (2012).

The paper's CD-SBT represents a wall by repulsive particles on the wall line and ghost
particles outside it, whose values are "approximated from the neighbouring fluid". hydrosph
builds a wall as a few layers of fixed particles of a ``wall`` material (the first layer half a
spacing outside the wall line, enough layers to fill the kernel support) and sets each wall
particle's pressure from the fluid around it (Adami et al. 2012, J. Comput. Phys. 231, Eq 27):

    p_w = [ sum_f p_f W_wf + (g - a_w) . sum_f rho_f r_wf W_wf ] / sum_f W_wf,   r_wf = x_w - x_f

so a wall under still water carries the hydrostatic pressure continued below the fluid. Walls are
at rest (a_w = 0); g is the gravity of ``terms.gravity`` when it is enabled, else zero. Wall
particles keep rho = rho0 and v = 0 (their density enters p_w / rho_w^2 of Eq 12; the
difference to the Adami density rho0 + p_w / c0^2 is p_w / (rho0 c0^2), below 0.5 % here).
With ``no_tension`` (default) negative wall pressures are set to zero so a free surface
touching a wall does not stick to it. The soft repulsive force of Eq 27-30 between fluid and the
first wall layer (term ``repulsion`` with ``between: [[fluid, wall]]``) keeps particles out.
"""

import numba
from pydantic import Field

from hydrosph.fields import FieldSpec
from hydrosph.pluginmanager import hookimpl
from hydrosph.plugins.gravity import gravity_of
from hydrosph.terms import PairTerm, PlanContext, TermParams


class WallPressureParams(TermParams):
    no_tension: bool = Field(True, description="clip negative wall pressures to zero")


@numba.njit(inline="always")
def _pair(i, j, xij, yij, r, w, gx, gy, f, c):
    # i: wall particle, j: fluid neighbour; xij = x_w - x_f
    return (w, w * (f.p[j] + f.rho[j] * (c.gx * xij + c.gy * yij)))


@numba.njit(inline="always")
def extrapolation_finish(i, sums, f, c):
    """(kernel sum, pressure): the Adami extrapolation's sums divided, clipped at 0 with
    ``c.no_tension`` (also the solid's pressure of ``interface_coupling``)."""
    wsum = sums[0]
    if wsum <= 0.0:
        return (0.0, 0.0)
    p = sums[1] / wsum
    if c.no_tension != 0.0 and p < 0.0:
        p = 0.0
    return (wsum, p)


class WallPressure(PairTerm):
    """Pressure of wall (dummy) particles from the neighbouring fluid (Adami et al. 2012)."""

    name = "wall_pressure"
    stage = "boundary"
    equations = "CD-SBT; Adami 2012 Eq 27"
    gradient = "plain"
    reads = ("p", "rho")
    writes = ("wall_weight",)
    overrides = ("p",)
    default_on = ("wall",)
    default_between = (("wall", "fluid"),)
    reads_params = ("gravity",)  # g of the extrapolation
    fields = (FieldSpec("wall_weight", "m-2",
                        "kernel sum of the fluid neighbours of a wall particle"),)
    Params = WallPressureParams
    pair = staticmethod(_pair)
    finish = staticmethod(extrapolation_finish)

    @classmethod
    def constants(cls, params, ctx: PlanContext):
        gx, gy = gravity_of(ctx)
        return {"no_tension": float(params.no_tension), "gx": gx, "gy": gy}


@hookimpl
def hydrosph_register_terms(registry):
    registry.add_term(WallPressure)
