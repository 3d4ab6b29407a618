"""The one list of component kinds: what the lab file calls each, its class, and its nonlinear rates.

Everything that treats components kind by kind reads :data:`KINDS`: the nonlinear kernel is
assembled from it (one loop per kind with rates, :mod:`nonlinear.kernel`), the plant builder
groups a lab's components by it (:mod:`nonlinear.model`), the report's parameter tables and the
per-kind tie test (``tests/test_kinds.py``) walk it.  A new kind is one module -- its ``PARAMS``,
its ``linear()`` port, its ``nonlinear()`` form and its rates function -- and one entry here.

A rates function has the kernel's one signature::

    rates(t, p, nodes, y, s, dy, qin, cap, aux, a, fluid, tab_t, tab_v)

``p`` its parameter row (named columns, :func:`linhydro.components.base.columns`), ``nodes`` its
ports' node indices, ``y``/``dy`` the whole state and its rates with its own states from ``s``,
``qin``/``cap`` the net flow into and the compliance at each node (it adds its share), ``aux``
the algebraic outputs with its own from ``a``, ``fluid`` the oil's row
(:data:`linhydro.components.base.FLUID`), ``tab_t``/``tab_v`` the plant's time series (schedules,
recorded profiles).  It must compile with numba's nopython mode.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from linhydro.components import accumulator, fixed_pump, line, loadframe, orifice, pump, relief, volume

__all__ = ["Kind", "KINDS", "kind_of", "RATE_KINDS"]


@dataclass(frozen=True)
class Kind:
    """One kind of component.

    Attributes
    ----------
    section : str
        Its table in the lab file (``[[loadframe]]``; ``[hpu]`` for the pumps).
    cls : type
        Its class: ``PARAMS``, ``from_table``, ``linear(ctx)``, ``nonlinear(ctx)``.
    rates : callable or None
        Its nonlinear rates function (the module docstring's signature); None for a kind that only
        holds oil at a node (its ``nonlinear()`` form gives volumes, no rates).
    label : str
        What the reports call it.
    columns : tuple of str
        The names of its nonlinear parameter row (its module's ``COLUMNS``).
    """

    section: str
    cls: type
    rates: Callable[..., None] | None
    label: str
    columns: tuple[str, ...] = ()


KINDS: tuple[Kind, ...] = (
    Kind("hpu", pump.Pump, pump.pump_rates, "pressure-compensated pump", pump.COLUMNS),
    Kind("hpu", fixed_pump.FixedPump, fixed_pump.fixed_pump_rates, "fixed-displacement pump", fixed_pump.COLUMNS),
    Kind("line", line.Line, line.line_rates, "line", line.COLUMNS),
    Kind("orifice", orifice.Orifice, orifice.orifice_rates, "orifice", orifice.COLUMNS),
    Kind("relief_valve", relief.ReliefValve, relief.relief_rates, "relief valve", relief.COLUMNS),
    Kind("accumulator", accumulator.Accumulator, accumulator.accumulator_rates, "accumulator", accumulator.COLUMNS),
    Kind("node", volume.Volume, None, "fitting volume"),
    Kind("loadframe", loadframe.Loadframe, loadframe.loadframe_rates, "loadframe", loadframe.COLUMNS),
)

#: the kinds with rates of their own, in the kernel's order
RATE_KINDS: tuple[Kind, ...] = tuple(k for k in KINDS if k.rates is not None)


def kind_of(component: object) -> Kind:
    """The registered kind of a component object."""
    for k in KINDS:
        if type(component) is k.cls:
            return k
    raise TypeError(f"{type(component).__name__} is not a registered component kind "
                    "(linhydro.components.registry.KINDS)")
