"""What every component shares: its name, its ports and the context of a linearisation."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from linhydro.errors import LabError
from linhydro.fluid import Fluid

__all__ = ["LinearContext", "TANK", "two_ports"]

#: the reserved node name of the tank: a node at the tank pressure, not a state of either model
TANK = "tank"


@dataclass(frozen=True)
class LinearContext:
    """The operating point a component is linearised at.

    Attributes
    ----------
    fluid : Fluid
        Oil properties.
    pressure : mapping of str to float
        Steady pressure at each node [Pa].
    flow : mapping of str to float
        Steady (mean) flow through each two-port component, from its first to its second port
        [m^3/s], and the mean supply flow drawn by each loadframe.
    tank_pressure : float
        Return/tank pressure [Pa].
    seed_capacitance : bool
        Use the seed's C = V/beta convention for accumulators (Eq. 3.2.4) instead of the
        gas-charged C = V_gas/(n P).
    line_segments : mapping of str to int
        Segment count of each line's lumped model.
    supply_flow : {"directional", "exact"}
        How a loadframe's supply flow is linearised: "directional" (the P->A land, the flow a
        loadframe moving in +x draws; default, for crosstalk) or "exact" (the strict derivative of
        all lands at the operating point, which vanishes at null -- used to tie the linear model to
        the nonlinear one).
    time : float
        Time [s] at which scheduled settings (relief valves, switching valves) are taken.
    velocity : mapping of str to float
        Operating velocity of each loadframe [m/s], the mean |v| of the motion it makes
        (:meth:`linhydro.components.Loadframe.tracked_velocity`); a loadframe missing here is
        taken at its command's.
    """

    fluid: Fluid
    pressure: Mapping[str, float]
    flow: Mapping[str, float]
    tank_pressure: float = 0.0
    seed_capacitance: bool = False
    line_segments: Mapping[str, int] = field(default_factory=dict)
    supply_flow: str = "directional"
    time: float = 0.0
    velocity: Mapping[str, float] = field(default_factory=dict)


def two_ports(table: Mapping[str, object], path: str) -> tuple[str, str]:
    """Read and check the ``from`` / ``to`` node names of a two-port component."""
    a, b = table.get("from"), table.get("to")
    for key, v in (("from", a), ("to", b)):
        if not isinstance(v, str) or not v.strip():
            raise LabError(f"{path}.{key}", f"got {v!r}; expected the name of a node.")
    if a == b:
        raise LabError(f"{path}.to", f"both ends are the node {a!r}; a two-port must join two nodes.")
    return str(a), str(b)
