"""The two elastic structures of the paper, for the stiffness checks of cantilever.py (SPH) and
plate_fem.py (finite-element continuum): dimensions and material as in the configs."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Structure:
    name: str
    length: float        # L [m], along y (clamped end at y = 0 in the cantilever tests)
    thickness: float     # t [m], along x
    density: float       # rho0 [kg m-3]
    bulk: float          # K [Pa], as in the config
    shear: float         # G [Pa], as in the config
    young: float         # E [Pa] for theory and finite elements
    poisson: float       # nu [1]
    dt: float            # SPH time step [s] at dx_full, scaled with dx
    dx_full: float       # the config's resolution [m]

    @property
    def plane_strain_modulus(self) -> float:
        """E / (1 - nu^2): the bending modulus of a 2D (plane-strain) plate."""
        return self.young / (1.0 - self.poisson ** 2)

    def euler_bernoulli(self, gx: float) -> dict[str, float]:
        """Beam theory with the plane-strain modulus: first free-free period (beta L = 4.730),
        first clamped-free period (1.875), static tip deflection under a lateral body force gx."""
        ei = self.plane_strain_modulus * self.thickness ** 3 / 12
        rho_a = self.density * self.thickness
        return {"free_period": 2 * math.pi / ((4.730 / self.length) ** 2 * math.sqrt(ei / rho_a)),
                "clamped_period": 2 * math.pi / (1.875 ** 2
                                                 * math.sqrt(ei / (rho_a * self.length ** 4))),
                "static": rho_a * gx * self.length ** 4 / (8 * ei)}


def _from_moduli(name, length, thickness, density, bulk, shear, dt, dx_full) -> Structure:
    young = 9.0 * bulk * shear / (3.0 * bulk + shear)
    poisson = (3.0 * bulk - 2.0 * shear) / (2.0 * (3.0 * bulk + shear))
    return Structure(name, length, thickness, density, bulk, shear, young, poisson, dt, dx_full)


STRUCTURES = {
    # paper 3.3 (Idelsohn 2008): K = 0.33e6, G = 0.5e6 are the rounded values of E = 1e6, nu = 0
    "plate": Structure("plate", 0.08, 0.012, 2500.0, 0.33e6, 0.5e6, 1.0e6, 0.0, 5.0e-6, 0.002),
    # paper 3.2 (Antoci 2007): E = 11.96 MPa, nu = 0.40 from K and G
    "gate": _from_moduli("gate", 0.079, 0.005, 1100.0, 2.0e7, 4.27e6, 2.5e-6, 0.001),
}
