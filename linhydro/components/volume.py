"""A lumped oil volume (fitting, tee, manifold block): C = V / beta (seed Eq. 2.2.7)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from linhydro.components.base import LinearContext, NonlinearContext, NonlinearForm
from linhydro.errors import LabError
from linhydro.linear import LinearPort
from linhydro.params import Param, parse_params

__all__ = ["Volume"]


@dataclass(frozen=True)
class Volume:
    """Oil volume at a node (a fitting or tee)."""

    name: str
    ports: tuple[str]
    volume: float

    PARAMS: ClassVar[tuple[Param, ...]] = (
        Param("volume", "m^3", "volume", "Oil volume of the fitting", default="0 m^3", inclusive=True),
    )

    @classmethod
    def from_table(cls, name: str, table: Mapping[str, object], path: str) -> Volume:
        """Build from a lab file's ``[[node]]`` table (keys ``name``, ``volume``)."""
        vals = parse_params(cls.PARAMS, table, path, extra_keys=("name",))
        if not name:
            raise LabError(f"{path}.name", "a node needs a name.")
        return cls(name=f"{name}_volume", ports=(name,), **vals)

    def report_label(self) -> str:
        """What the report's table calls it: the node it is the fitting of."""
        return f"node {self.ports[0]}"

    def report_texts(self) -> list[tuple[str, str, str]]:
        """No rows before its parameters: its label names its node."""
        return []

    def capacitance(self, ctx: LinearContext) -> float:
        """V / beta [m^3/Pa], beta at the node's operating pressure (entrained air)."""
        p = ctx.pressure.get(self.ports[0], ctx.tank_pressure)
        return self.volume * ctx.fluid.compressibility(p)

    def nonlinear(self, ctx: NonlinearContext) -> NonlinearForm:
        """Oil at its node: no rates of its own, a compliance V/beta the node's equation takes."""
        return NonlinearForm(self.ports, (), volumes=((self.ports[0], self.volume,
                                                       self.volume / ctx.fluid.bulk_modulus),))

    def linear(self, ctx: LinearContext) -> LinearPort:
        """A pure capacitance at its node."""
        return LinearPort(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.zeros((1, 1)), 1,
                          np.array([self.capacitance(ctx)]))
