"""Hydraulic fluid properties."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

from linhydro.params import Param, parse_params

__all__ = ["Fluid", "P_ATM", "release_compliance"]

#: atmospheric pressure [Pa]: linhydro's pressures are gauge, the tank's air at 0
P_ATM = 101325.0


def release_compliance(p: float, v_oil: float, alpha: float) -> float:
    """Compliance [m^3/Pa] of the air that comes out of solution below atmospheric pressure.

    Oil saturated with air at the tank releases it when its gauge pressure ``p`` falls below 0
    (gaseous cavitation; Merritt 1967, section 2.5; Simscape's isothermal liquid uses the same
    idea).  A released volume ``alpha V (P_atm / p_abs + p_abs / P_atm - 2)`` (isothermal, growing
    from zero at atmospheric) has ``C = alpha V (P_atm / p_abs^2 - 1 / P_atm)``: continuous at
    atmospheric (no jump for the integrator), unbounded towards vacuum, so ``p_abs`` never reaches
    it.  Zero at and above atmospheric: the linear models, taken at working pressures, never see it.
    """
    if p >= 0.0:
        return 0.0
    p_abs = p + P_ATM
    if p_abs < 0.05 * P_ATM:        # a floor far below any released-air state, for trial steps
        p_abs = 0.05 * P_ATM
    return alpha * v_oil * (P_ATM / (p_abs * p_abs) - 1.0 / P_ATM)


@dataclass(frozen=True)
class Fluid:
    """A hydraulic oil.

    Attributes are SI: density [kg/m^3], bulk_modulus [Pa] (effective, isentropic tangent),
    kinematic_viscosity [m^2/s].
    """

    density: float
    bulk_modulus: float
    kinematic_viscosity: float
    air_release_fraction: float = 0.001

    PARAMS: ClassVar[tuple[Param, ...]] = (
        Param("density", "kg/m^3", "density", "Density; seed Table 2.1 (DTE 25: 880 kg/m^3)"),
        Param("bulk_modulus", "Pa", "pressure", "Effective bulk modulus of the oil"),
        Param("kinematic_viscosity", "m^2/s", "viscosity", "Kinematic viscosity at working temperature"),
        Param("air_release_fraction", "", "dimensionless", "Air released per volume of oil below atmospheric "
              "pressure (gaseous cavitation in the nonlinear model: return lines after a sudden stop)",
              default=0.001, inclusive=True, maximum=0.2),
    )

    @classmethod
    def from_table(cls, table: Mapping[str, object], path: str = "fluid") -> Fluid:
        """Build from a lab file's ``[fluid]`` table."""
        return cls(**parse_params(cls.PARAMS, table, path))

    @property
    def dynamic_viscosity(self) -> float:
        """mu = rho * nu [Pa s]."""
        return self.density * self.kinematic_viscosity

    @property
    def speed_of_sound(self) -> float:
        """c = sqrt(beta / rho) [m/s] in a rigid pipe."""
        return math.sqrt(self.bulk_modulus / self.density)
