"""Pump flow ripple: the delivered flow's pulsation at the piston-passing frequency.

An axial-piston pump delivers through z pistons, each pushing oil only on its delivery half
turn, so the summed flow pulsates about its mean.  Its kinematic part (Ivantysyn & Ivantysynova,
*Hydrostatic Pumps and Motors*, 2001, section 4.2; Manring, *Fluid Power Pumps and Motors*, 2013,
ch. 6) has the peak-to-peak non-uniformity::

    delta = (Q_max - Q_min) / Q_mean = (pi / (2 z)) tan(pi / (4 z))    z odd, at 2 z n
                                       (pi / z) tan(pi / (2 z))          z even, at z n

(n the shaft speed in rev/s): 1.5 % for nine pistons, at 18 times the shaft speed.  The oil's
compression in each cylinder as it opens to the outlet adds more, and the measured ripple is
usually a few times the kinematic one, so the lab file gives the ripple's amplitude as a share
of the delivered flow (its fundamental; the harmonics are not modelled) and its frequency::

    Q_delivered(t) = q (1 + a sin(2 pi f t + phi))

with ``a`` = ``flow_ripple``, ``f`` = ``ripple_frequency`` and ``phi`` = ``ripple_phase``.  In the
nonlinear model it multiplies the pump's delivery (:func:`ripple_factor`, called by the kernel);
in the linear model it is an exogenous flow source of amplitude ``a q0`` at ``f`` at the pump's
node, whose pressures :func:`linhydro.analysis` reports beside the loadframes' ripple.
"""

from __future__ import annotations

import math

from linhydro.params import Param

__all__ = ["ripple_factor", "kinematic_ripple", "RIPPLE_PARAMS", "check_ripple"]

#: the ripple's parameters, shared by the PID pump and the fixed-displacement pump
RIPPLE_PARAMS: tuple[Param, ...] = (
    Param("flow_ripple", "", "dimensionless", "Amplitude of the delivered flow's ripple as a share of the "
          "delivered flow (its fundamental; 0 for none): a fraction, e.g. 0.02", default=0.0, inclusive=True,
          maximum=0.5),
    Param("ripple_frequency", "Hz", "frequency", "Frequency of the flow ripple: pistons x shaft speed "
          "(twice that for an odd number of pistons); 0 Hz: none declared", default="0 Hz", inclusive=True),
    Param("ripple_phase", "rad", "dimensionless", "Phase of the ripple at t = 0 (fitted with its amplitude)",
          default="0 rad", minimum=None),
)


def check_ripple(vals: dict[str, float], path: str) -> None:
    """A ripple needs its frequency: refuse ``flow_ripple > 0`` at ``ripple_frequency = 0``."""
    from linhydro.errors import LabError

    if vals["flow_ripple"] > 0 and vals["ripple_frequency"] == 0:
        raise LabError(f"{path}.ripple_frequency", f"flow_ripple is {vals['flow_ripple']:g} but no frequency is "
                       "given: give the piston-passing frequency (pistons x shaft speed, twice that for an odd "
                       "number of pistons), e.g. ripple_frequency = \"270 Hz\".")


def ripple_factor(t: float, fraction: float, frequency: float, phase: float) -> float:
    """The delivered flow's multiplier ``1 + a sin(2 pi f t + phi)`` at time t [s]."""
    if fraction == 0.0:
        return 1.0
    return 1.0 + fraction * math.sin(2.0 * math.pi * frequency * t + phase)


def kinematic_ripple(pistons: int) -> tuple[float, int]:
    """Kinematic flow non-uniformity of an axial-piston pump with ``pistons`` (>= 2) pistons.

    Each piston delivers ``max(0, sin(theta + 2 pi i / z))`` (a sinusoidal stroke, delivering on
    its half turn); the closed forms are those of the sum (one piston alone is not covered: its
    flow stops for half a turn).

    Returns
    -------
    (float, int)
        ``(Q_max - Q_min) / Q_mean`` and the ripple's order (its frequency in multiples of the
        shaft speed: 2 z for an odd z, z for an even one).
    """
    z = int(pistons)
    if z < 2:
        raise ValueError(f"pistons: got {pistons!r}; the closed forms need at least two pistons.")
    if z % 2:
        return math.pi / (2 * z) * math.tan(math.pi / (4 * z)), 2 * z
    return math.pi / z * math.tan(math.pi / (2 * z)), z
