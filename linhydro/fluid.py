"""Hydraulic fluid properties."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

from linhydro.params import Param, parse_params

__all__ = ["Fluid", "P_ATM", "release_compliance", "entrained_air_excess"]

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


def entrained_air_excess(p: float, beta: float, x0: float, n: float) -> float:
    """Compressibility [1/Pa] that undissolved air adds to the oil at gauge pressure ``p``.

    Oil carrying a volume fraction ``x0`` of air bubbles at atmospheric pressure (an
    air-free liquid of bulk modulus ``beta``, bubbles compressed polytropically with exponent
    ``n``) has, at absolute pressure ``P``, a gas share ``g = x0 (P_atm / P)^(1/n)`` per
    ``1 - x0`` of liquid and the mixture's compressibility::

        1 / beta_eff = ((1 - x0) / beta + g / (n P)) / ((1 - x0) + g)

    (Merritt, *Hydraulic Control Systems*, 1967, section 2.3; the effective bulk modulus of Yu,
    Chen and Lu, 1994, reviewed by Gholizadeh, Burton and Schoenau, 2011).  Returned is its
    excess over the air-free oil's, ``1/beta_eff - 1/beta = g (1/(n P) - 1/beta) / ((1 - x0) + g)``:
    large near atmospheric pressure, 1-3 % of the oil's own at 100-200 bar for x0 = 1 %.
    Zero without air.  Below a twentieth of an atmosphere ``P`` is held there (the released-air
    law's floor, :func:`release_compliance`).
    """
    if x0 <= 0.0:
        return 0.0
    p_abs = p + P_ATM
    if p_abs < 0.05 * P_ATM:
        p_abs = 0.05 * P_ATM
    g = x0 * (P_ATM / p_abs) ** (1.0 / n)
    return g * (1.0 / (n * p_abs) - 1.0 / beta) / ((1.0 - x0) + g)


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
    entrained_air: float = 0.0
    entrained_air_exponent: float = 1.4

    PARAMS: ClassVar[tuple[Param, ...]] = (
        Param("density", "kg/m^3", "density", "Density; seed Table 2.1 (DTE 25: 880 kg/m^3)"),
        Param("bulk_modulus", "Pa", "pressure", "Effective bulk modulus of the oil"),
        Param("kinematic_viscosity", "m^2/s", "viscosity", "Kinematic viscosity at working temperature"),
        Param("air_release_fraction", "", "dimensionless", "Air released per volume of oil below atmospheric "
              "pressure (gaseous cavitation in the nonlinear model: return lines after a sudden stop)",
              default=0.001, inclusive=True, maximum=0.2),
        Param("entrained_air", "", "dimensionless", "Undissolved air carried by the oil, as a volume fraction "
              "at atmospheric pressure: a pressure-dependent effective bulk modulus in both models",
              default=0.0, inclusive=True, maximum=0.2),
        Param("entrained_air_exponent", "", "dimensionless", "Polytropic exponent of the entrained air's "
              "bubbles (1 isothermal, 1.4 adiabatic)", default=1.4, minimum=1.0, inclusive=True, maximum=1.4),
    )

    @classmethod
    def from_table(cls, table: Mapping[str, object], path: str = "fluid") -> Fluid:
        """Build from a lab file's ``[fluid]`` table."""
        return cls(**parse_params(cls.PARAMS, table, path))

    def compressibility(self, p: float) -> float:
        """1 / beta_eff [1/Pa] at gauge pressure ``p``: the oil's and its entrained air's
        (:func:`entrained_air_excess`)."""
        return 1.0 / self.bulk_modulus + entrained_air_excess(p, self.bulk_modulus, self.entrained_air,
                                                              self.entrained_air_exponent)

    def bulk_modulus_at(self, p: float) -> float:
        """Effective bulk modulus [Pa] at gauge pressure ``p`` (``bulk_modulus`` without entrained air)."""
        return 1.0 / self.compressibility(p)

    @property
    def dynamic_viscosity(self) -> float:
        """mu = rho * nu [Pa s]."""
        return self.density * self.kinematic_viscosity

    @property
    def speed_of_sound(self) -> float:
        """c = sqrt(beta / rho) [m/s] in a rigid pipe."""
        return math.sqrt(self.bulk_modulus / self.density)
