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

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from linhydro.components import (
    accumulator,
    check_valve,
    fixed_pump,
    line,
    loadframe,
    manifold,
    orifice,
    pump,
    relief,
    volume,
)

__all__ = ["BRANCH_KINDS", "Kind", "KINDS", "components_of", "derived_defaults", "kind_named", "kind_of",
           "kind_of_section", "RATE_KINDS", "report_label", "report_params", "report_texts", "table_params"]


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
    field : str
        The :class:`linhydro.lab.Lab` attribute that holds the lab's components of the kind
        (``lab.orifices``); ``""`` for the pumps (``lab.pump``).
    branch : bool
        A two-port branch of the network (``from``/``to`` nodes).  The parser reads every branch
        kind's section into ``lab.branches`` and the operating point solves each with its own
        steady law: ``pressure_drop(q, fluid)`` (a closed-form drop, odd in q: line, orifice) or
        ``steady_flows(p_from, p_to, t, fluid) -> (q_in, q_out)`` (the flow into it at its first
        port and out of it at its second, equal unless it drains to the tank).
    """

    section: str
    cls: type
    rates: Callable[..., None] | None
    label: str
    columns: tuple[str, ...] = ()
    field: str = ""
    branch: bool = False


KINDS: tuple[Kind, ...] = (
    Kind("hpu", pump.Pump, pump.pump_rates, "pressure-compensated pump", pump.COLUMNS),
    Kind("hpu", fixed_pump.FixedPump, fixed_pump.fixed_pump_rates, "fixed-displacement pump", fixed_pump.COLUMNS),
    Kind("line", line.Line, line.line_rates, "line", line.COLUMNS, "lines", branch=True),
    Kind("orifice", orifice.Orifice, orifice.orifice_rates, "orifice", orifice.COLUMNS, "orifices", branch=True),
    Kind("relief_valve", relief.ReliefValve, relief.relief_rates, "relief valve", relief.COLUMNS, "reliefs",
         branch=True),
    Kind("check_valve", check_valve.CheckValve, check_valve.check_valve_rates, "check valve", check_valve.COLUMNS,
         "check_valves", branch=True),
    Kind("manifold", manifold.Manifold, manifold.manifold_rates, "service manifold", manifold.COLUMNS, "manifolds",
         branch=True),
    Kind("accumulator", accumulator.Accumulator, accumulator.accumulator_rates, "accumulator", accumulator.COLUMNS,
         "accumulators"),
    Kind("node", volume.Volume, None, "fitting volume", field="volumes"),
    Kind("loadframe", loadframe.Loadframe, loadframe.loadframe_rates, "loadframe", loadframe.COLUMNS,
         "loadframes"),
)

#: the kinds with rates of their own, in the kernel's order
RATE_KINDS: tuple[Kind, ...] = tuple(k for k in KINDS if k.rates is not None)


#: the two-port branch kinds, in the registry's order (the parser's and ``lab.branches``' order)
BRANCH_KINDS: tuple[Kind, ...] = tuple(k for k in KINDS if k.branch)

_BY_CLASS = {k.cls: k for k in KINDS}


def kind_of(component: object) -> Kind:
    """The registered kind of a component object."""
    k = _BY_CLASS.get(type(component))
    if k is not None:
        return k
    raise TypeError(f"{type(component).__name__} is not a registered component kind "
                    "(linhydro.components.registry.KINDS)")


def kind_named(section: str) -> Kind:
    """The registered kind whose lab-file table is ``section`` (the first, for ``"hpu"``)."""
    for k in KINDS:
        if k.section == section:
            return k
    raise KeyError(f"no registered kind reads [[{section}]]; they are {', '.join(k.section for k in KINDS)}")


def kind_of_section(section: str) -> Kind:
    """The registered branch kind read from the lab file's ``[[section]]`` tables."""
    for k in BRANCH_KINDS:
        if k.section == section:
            return k
    raise KeyError(f"no registered two-port kind reads [[{section}]]; they are "
                   f"{', '.join(k.section for k in BRANCH_KINDS)}")


# ---- what the tables and reports read from each kind ---------------------------------------------
# A kind's class may declare these; what it does not declare is taken generically here, so a new
# kind appears in ``analyze``'s defaults and components and in the report's parameter table with
# no other file changed.

def components_of(lab: Any, kind: Kind) -> tuple[Any, ...]:
    """The lab's components of ``kind``, in file order (the pump for its kind of pump, else none)."""
    if kind.branch:
        return tuple(b for b in lab.branches if type(b) is kind.cls)
    if kind.field:
        return tuple(getattr(lab, kind.field))
    return (lab.pump,) if type(lab.pump) is kind.cls else ()


def table_params(kind: Kind) -> tuple[Any, ...]:
    """Every key of the kind's table with a declared default: its ``TABLE_PARAMS`` if it declares
    keys beyond its ``PARAMS`` (a line's ``kind``), else its ``PARAMS``."""
    return getattr(kind.cls, "TABLE_PARAMS", kind.cls.PARAMS)


def derived_defaults(kind: Kind, table: Mapping[str, Any]) -> list[tuple[str, object, float | None, str]]:
    """The values the kind takes when ``table`` leaves them out that no ``Param`` default gives
    (computed from the lab): ``(name, value as said, SI value or None, SI unit)``."""
    f = getattr(kind.cls, "derived_defaults", None)
    return f(table) if f is not None else []


def report_label(component: Any) -> str:
    """What the report calls a component: its ``report_label()``, else its kind's label and name."""
    f = getattr(component, "report_label", None)
    return f() if f is not None else f"{kind_of(component).label} {component.name}"


def report_params(component: Any) -> tuple[Any, ...]:
    """The parameters the report lists for a component: its ``report_params()``, else ``PARAMS``."""
    f = getattr(component, "report_params", None)
    return f() if f is not None else type(component).PARAMS


def report_texts(component: Any) -> list[tuple[str, str, str]]:
    """(parameter, description, text) rows the report gives a component before its parameters:
    its ``report_texts()``, else the nodes a branch joins or the node a one-port sits on."""
    f = getattr(component, "report_texts", None)
    if f is not None:
        return f()
    if kind_of(component).branch:
        return [("connects", "Nodes it joins", " → ".join(component.ports))]
    return [("node", "Node it sits on", component.ports[0])]
