"""Newtonian viscous stress of the fluid, Eq 4 and Eq 13-14:

    eps_i = sum_j V_j [ v_ji (x) grad_i W_ij + (v_ji (x) grad_i W_ij)^T
                        - 2/3 (v_ji . grad_i W_ij) I ],      V_j = m_j / rho_j    (Eq 14, 4)
    dv_i/dt += sum_j m_j (mu_i eps_i / rho_i^2 + mu_j eps_j / rho_j^2) . grad_i W_ij  (Eq 13)

``strain_rate`` computes eps (stage ``boundary``, KGC-corrected gradient by default) on fluid
particles; ``viscosity`` adds the viscous acceleration in the interaction pass (plain gradient:
antisymmetric, conserves momentum). mu is the fluid material's ``viscosity``; solids and walls
have mu = 0, so across the interface only the fluid's viscous stress acts, on both sides.
Enabling ``viscosity`` enables ``strain_rate`` with it.
"""

import numba

from hydrosph.fields import SYM2, FieldSpec
from hydrosph.pluginmanager import hookimpl
from hydrosph.terms import MOVING, PairTerm, TermParams


@numba.njit(inline="always")
def _strain_pair(i, j, xij, yij, r, w, gx, gy, f, c):
    v = f.v
    ux = v[j, 0] - v[i, 0]
    uy = v[j, 1] - v[i, 1]
    div = (ux * gx + uy * gy) * (2.0 / 3.0)
    return (2.0 * ux * gx - div, ux * gy + uy * gx, 2.0 * uy * gy - div)  # (Eq 14), times V_j


class StrainRate(PairTerm):
    """Strain-rate tensor of the fluid (Eq 4, 14)."""

    name = "strain_rate"
    stage = "boundary"
    equations = "Eq 4, 14"
    reads = ("v", "m", "rho")
    writes = ("strain_rate",)
    pair_symmetry = "symmetric"
    pair_weight = "m/rho"
    default_on = ("fluid",)
    fields = (FieldSpec("strain_rate", "s-1", "rate of shear strain epsilon of Eq 4", SYM2),)
    Params = TermParams
    pair = staticmethod(_strain_pair)


@numba.njit(inline="always")
def _viscous_pair(i, j, xij, yij, r, w, gx, gy, f, c):
    e = f.strain_rate
    ai = f.mu[i] / (f.rho[i] * f.rho[i])
    aj = f.mu[j] / (f.rho[j] * f.rho[j])
    sxx = ai * e[i, 0] + aj * e[j, 0]
    sxy = ai * e[i, 1] + aj * e[j, 1]
    syy = ai * e[i, 2] + aj * e[j, 2]
    return (sxx * gx + sxy * gy, sxy * gx + syy * gy)  # (Eq 13), times m_j


class Viscosity(PairTerm):
    """Newtonian viscous force (Eq 13) from the strain rate of Eq 14."""

    name = "viscosity"
    stage = "interaction"
    equations = "Eq 13-14"
    gradient = "plain"
    default_on = MOVING
    default_between = (("fluid", "fluid"), ("fluid", "solid"), ("fluid", "wall"))
    reads = ("strain_rate", "mu", "rho", "m")
    accumulates = ("a",)
    pair_symmetry = "antisymmetric"
    pair_weight = "m"
    companions = (StrainRate,)
    Params = TermParams
    pair = staticmethod(_viscous_pair)


@hookimpl
def hydrosph_register_terms(registry):
    registry.add_term(Viscosity)
