"""Physical unit systems: code units with mu0 = 1 (magnetic pressure B^2 / 2) tied to
cgs by a length, a mass and a time, and the conversions a galaxy run needs (G in code
units, Gauss, diffusivities in cm^2 / s), plus the ``/Units`` attributes of a snapshot.

In Gaussian units the magnetic pressure is B_G^2 / (8 pi); in code units it is
B^2 / 2 in units of the pressure unit P_u = M_u / (L_u T_u^2), so
B_G = sqrt(4 pi P_u) B. Snapshots give B the SWIFT dimension mass / (time^2 current)
with the current in amperes, where 1 G = 1e-4 T = 0.1 g s^-2 A^-1; so the current unit
is chosen as M_u / (T_u^2 0.1 B_u) with B_u = sqrt(4 pi P_u) Gauss, and readers
(swiftsimio, yt) then convert B to tesla or gauss correctly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

GRAVITATIONAL_CONSTANT_CGS = 6.67430e-8  # cm^3 g^-1 s^-2 (CODATA 2018)
KPC_CM = 3.0856775814913673e21  # IAU 2012 au x 648000 / pi x 1000
SOLAR_MASS_G = 1.988409870698051e33  # IAU 2015 nominal GM_sun / G (CODATA 2018)
GYR_S = 3.15576e16  # Julian gigayear
KM_S_CM_S = 1e5


@dataclass(frozen=True)
class UnitSystem:
    """Code units of length, mass and time in cgs; mu0 = 1 for the field."""

    length_cm: float = 1.0
    mass_g: float = 1.0
    time_s: float = 1.0

    def __post_init__(self):
        for name in ("length_cm", "mass_g", "time_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")

    @property
    def velocity_cm_s(self) -> float:
        return self.length_cm / self.time_s

    @property
    def pressure_cgs(self) -> float:
        return self.mass_g / (self.length_cm * self.time_s**2)

    @property
    def magnetic_field_gauss(self) -> float:
        """The Gauss value of one code unit of B: sqrt(4 pi P_u)."""
        return math.sqrt(4.0 * math.pi * self.pressure_cgs)

    @property
    def gravitational_constant(self) -> float:
        """G in code units."""
        return GRAVITATIONAL_CONSTANT_CGS * self.mass_g * self.time_s**2 / self.length_cm**3

    def gauss_to_code(self, b_gauss: float) -> float:
        return b_gauss / self.magnetic_field_gauss

    def diffusivity_to_code(self, eta_cm2_s: float) -> float:
        """A diffusivity (cm^2 / s) in code units L_u^2 / T_u."""
        return eta_cm2_s * self.time_s / self.length_cm**2

    def snapshot_units(self) -> dict[str, float]:
        """The ``units`` of :func:`jaxspmhd.run.io.write_snapshot` (module docstring)."""
        # B in g s^-2 A^-1 is 0.1 times B in gauss
        current = self.mass_g / (self.time_s**2 * 0.1 * self.magnetic_field_gauss)
        return {
            "mass": self.mass_g,
            "length": self.length_cm,
            "time": self.time_s,
            "current": current,
            "temperature": 1.0,
        }


CODE = UnitSystem()
"""Dimensionless code units (every unit 1 in cgs), the default of every problem."""

GALACTIC = UnitSystem(KPC_CM, SOLAR_MASS_G, GYR_S)
"""kpc, solar mass, Gyr: G = 4.4985e-6, a velocity unit of 0.9778 km/s."""
