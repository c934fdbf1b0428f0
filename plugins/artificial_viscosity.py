"""Monaghan artificial viscosity, Eq 18 (the Pi_ab term of Eq 17):

    Pi_ij = (-alpha c_ij phi_ij + beta phi_ij^2) / rho_ij    if v_ij . x_ij < 0
    Pi_ij = 0                                              otherwise
    phi_ij = h v_ij . x_ij / (r_ij^2 + (0.1 h)^2),  c_ij, rho_ij: pair means

(the paper's Eq 18b repeats "< 0": the second case is v_ij . x_ij >= 0). It enters the
momentum equation like a pressure: dv_i/dt -= sum_j m_j Pi_ij grad_i W_ij, so it is
antisymmetric and conserves momentum.

Fluids usually need far less artificial viscosity than solids: ``fluid_alpha`` / ``fluid_beta``
(default: alpha / beta) apply to every pair with a fluid particle in it (fluid-fluid,
fluid-solid, fluid-wall).
"""

import numba
from pydantic import Field

from hydrosph.fields import FLUID
from hydrosph.pluginmanager import hookimpl
from hydrosph.terms import BULK_PAIRS, MOVING, PairTerm, PlanContext, TermParams


class ArtificialViscosityParams(TermParams):
    alpha: float = Field(1.0, ge=0.0, le=10.0, description="linear coefficient alpha_Pi [1]")
    beta: float = Field(1.0, ge=0.0, le=10.0, description="quadratic coefficient beta_Pi [1]")
    fluid_alpha: float | None = Field(None, ge=0.0, le=10.0,
                                      description="alpha for pairs with a fluid particle [1]; "
                                      "null = alpha")
    fluid_beta: float | None = Field(None, ge=0.0, le=10.0,
                                     description="beta for pairs with a fluid particle [1]; "
                                     "null = beta")
    eta: float = Field(0.1, gt=0.0, le=1.0,
                       description="singularity guard varphi = eta * h [1] (paper: 0.1)")


@numba.njit(inline="always")
def _pair(i, j, xij, yij, r, w, gx, gy, f, c):
    v = f.v
    vx = v[i, 0] - v[j, 0]
    vy = v[i, 1] - v[j, 1]
    vr = vx * xij + vy * yij
    if vr >= 0.0:
        return (0.0, 0.0)                                    # (Eq 18b)
    phi = c.h * vr / (r * r + c.eta2)
    cij = 0.5 * (f.c0[i] + f.c0[j])
    rhoij = 0.5 * (f.rho[i] + f.rho[j])
    if f.phase[i] == FLUID or f.phase[j] == FLUID:  # a fluid in the pair
        alpha = c.fluid_alpha
        beta = c.fluid_beta
    else:
        alpha = c.alpha
        beta = c.beta
    pi = (-alpha * cij * phi + beta * phi * phi) / rhoij     # (Eq 18a)
    return (-pi * gx, -pi * gy)                              # times m_j (Eq 17)


class ArtificialViscosity(PairTerm):
    """Monaghan artificial viscosity (Eq 18)."""

    name = "artificial_viscosity"
    stage = "interaction"
    default_on = MOVING
    default_between = BULK_PAIRS
    #: plain by default: with KGC the force loses its i<->j antisymmetry and the rings case
    #: fractures (docs/physics.md, "Where KGC is applied"); override with terms.<name>.gradient
    gradient = "plain"
    equations = "Eq 17-18"
    reads = ("v", "rho", "c0", "m", "phase")
    accumulates = ("a",)
    pair_symmetry = "antisymmetric"
    pair_weight = "m"
    Params = ArtificialViscosityParams
    pair = staticmethod(_pair)

    @classmethod
    def constants(cls, params, ctx: PlanContext):
        fa = params.alpha if params.fluid_alpha is None else params.fluid_alpha
        fb = params.beta if params.fluid_beta is None else params.fluid_beta
        return {"alpha": params.alpha, "beta": params.beta, "fluid_alpha": fa, "fluid_beta": fb,
                "h": ctx.h,
                "eta2": (params.eta * ctx.h) ** 2}


@hookimpl
def hydrosph_register_terms(registry):
    registry.add_term(ArtificialViscosity)
