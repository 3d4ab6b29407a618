"""Hydraulic fluid properties."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

from linhydro.params import Param, parse_params

__all__ = ["Fluid"]


@dataclass(frozen=True)
class Fluid:
    """A hydraulic oil.

    Attributes are SI: density [kg/m^3], bulk_modulus [Pa] (effective, isentropic tangent),
    kinematic_viscosity [m^2/s].
    """

    density: float
    bulk_modulus: float
    kinematic_viscosity: float

    PARAMS: ClassVar[tuple[Param, ...]] = (
        Param("density", "kg/m^3", "density", "Density; seed Table 2.1 (DTE 25: 880 kg/m^3)"),
        Param("bulk_modulus", "Pa", "pressure", "Effective bulk modulus of the oil"),
        Param("kinematic_viscosity", "m^2/s", "viscosity", "Kinematic viscosity at working temperature"),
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
