"""The lab's parameters in SI and US units, read from each component's ``Param`` declarations.

Every component class declares its parameters once (:class:`linhydro.params.Param`: name, SI
unit, display kind, meaning); this module walks a lab's components and reads each declared
value off the component, so the table cannot drift from what the models use.  It also lists
what a design changes against the base lab, parameter by parameter.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

from linhydro.commands import Hold, Profile, Ramp, Sine, Step, Sweep
from linhydro.components.registry import KINDS, components_of, report_label, report_params, report_texts
from linhydro.fluid import Fluid
from linhydro.lab import Analysis, Lab
from linhydro.params import Param
from reports.document import Paragraph, Section, Table
from reports.formatting import DASH, si_and_us, si_us

__all__ = ["Entry", "entries", "parameters_section", "changes_section", "command_text"]

# The tank pressure is declared inside linhydro.lab.lab_from_dict; this is the same declaration.
_TANK = Param("pressure", "Pa", "pressure", "Tank (return) pressure")


@dataclass(frozen=True)
class Entry:
    """One parameter of one component, with its SI value (or a text for a command)."""

    component: str
    parameter: str
    description: str
    value: float | None
    kind: str
    unit: str
    text: str = ""

    def cells(self) -> tuple[str, str]:
        """(SI, US) display texts."""
        if self.value is None:
            return self.text, DASH
        return si_us(self.value, self.kind, self.unit)


def command_text(cmd: object) -> str:
    """A loadframe command in words, SI with US beside."""
    if isinstance(cmd, Step):
        return f"step of {si_and_us(cmd.amplitude, 'length')} at {cmd.time:g} s"
    if isinstance(cmd, Sine):
        out = f"sine of {si_and_us(cmd.amplitude, 'length')} amplitude at {cmd.frequency:g} Hz"
        if cmd.offset:
            out += f" about {si_and_us(cmd.offset, 'length')}"
        if cmd.start:
            out += f", from {cmd.start:g} s"
        return out
    if isinstance(cmd, Ramp):
        return (f"ramp at {cmd.rate * 1e3:.4g} mm/s ({cmd.rate / 0.0254:.4g} in/s) from {cmd.start:g} s "
                f"for {cmd.duration:g} s")
    if isinstance(cmd, Sweep):                 # before Profile: a sweep is a profile in closed form
        out = (f"{'logarithmic' if cmd.law == 'log' else 'linear'} sweep of {si_and_us(cmd.amplitude, 'length')} "
               f"amplitude from {cmd.start_frequency:g} Hz to {cmd.end_frequency:g} Hz over {cmd.duration:g} s")
        if cmd.offset:
            out += f" about {si_and_us(cmd.offset, 'length')}"
        return out + (f", from {cmd.start:g} s" if cmd.start else "") + ", then held"
    if isinstance(cmd, Profile):
        return f"recorded profile {cmd.source} ({len(cmd.time)} points over {cmd.time[-1] - cmd.time[0]:g} s)"
    if isinstance(cmd, Hold):
        return "hold at mid-stroke"
    return type(cmd).__name__


def _declared(label: str, obj: Any, params: tuple[Param, ...]) -> Iterator[Entry]:
    for p in params:
        value = getattr(obj, p.name)
        if value is None:
            continue
        if not isinstance(value, int | float):     # a schedule: said in words, not a number
            yield _text(label, p.name, p.description, "scheduled (see the lab file)")
            continue
        yield Entry(label, p.name, p.description, float(value), p.kind, p.unit)



def _text(component: str, parameter: str, description: str, text: str) -> Entry:
    return Entry(component, parameter, description, None, "", "", text)


def _joins(ports: tuple[str, ...]) -> str:
    return " \u2192 ".join(ports)


def entries(lab: Lab) -> list[Entry]:
    """Every declared parameter of every component of ``lab``.

    Parameters
    ----------
    lab : Lab
        The lab.

    Returns
    -------
    list of Entry
        Fluid, HPU, tank, analysis settings, lines, orifices, accumulators, node volumes, loadframes
        (with how each is connected and its command), in that order.
    """
    out: list[Entry] = []
    out += _declared("fluid", lab.fluid, Fluid.PARAMS)
    out += _declared(f"HPU {lab.pump.name}", lab.pump, type(lab.pump).PARAMS)
    out.append(Entry("tank", _TANK.name, _TANK.description, lab.tank_pressure, _TANK.kind, _TANK.unit))
    out += _declared("analysis", lab.analysis, Analysis.PARAMS)
    if lab.analysis.ripple_frequency is not None:
        out += _declared("analysis", lab.analysis, (Analysis.RIPPLE,))
    for k in KINDS:                 # every registered kind, from its own declarations
        if k.section == "hpu":
            continue
        for comp in components_of(lab, k):
            label = report_label(comp)
            out += [_text(label, name, desc, text) for name, desc, text in report_texts(comp)]
            out += _declared(label, comp, report_params(comp))
            if getattr(comp, "command", None) is not None:
                out.append(_text(label, "command", "Position command", command_text(comp.command)))
    return out


def parameters_section(lab: Lab) -> Section:
    """The lab's parameters, one row per declared parameter, SI and US columns.

    Parameters
    ----------
    lab : Lab
        The base lab.

    Returns
    -------
    Section
        The "Lab parameters" section.
    """
    rows = []
    last = ""
    for e in entries(lab):
        si, us = e.cells()
        rows.append((e.component if e.component != last else "", e.parameter, e.description, si, us))
        last = e.component
    return Section("parameters", [
        Paragraph("Every value the models use, as the lab file gave it or as its declared default, "
                  "converted once to SI; the US customary value is beside it. Each row's meaning comes "
                  "from the component's own parameter declaration."),
        Table(f"Parameters of {lab.name}", ("component", "parameter", "meaning", "SI", "US"), tuple(rows),
              note="A dash: the US unit is the SI one (Hz, s) or there is none (gains, coefficients)."),
    ])


def _same(a: Entry, b: Entry) -> bool:
    if a.value is None or b.value is None:
        return a.text == b.text
    return math.isclose(a.value, b.value, rel_tol=1e-9, abs_tol=0.0)


def changes_rows(base: Lab, design: Lab) -> list[tuple[str, str, str, str]]:
    """What ``design`` changes against ``base``.

    Parameters
    ----------
    base, design : Lab
        The two labs.

    Returns
    -------
    list of tuple of str
        (component, parameter, base value, design value) for every parameter that differs, is added
        or is removed ("(none)" on the side that lacks it).
    """
    def show(e: Entry | None) -> str:
        if e is None:
            return "(none)"
        si, us = e.cells()
        return si if us == DASH else f"{si} ({us})"

    old = {(e.component, e.parameter): e for e in entries(base)}
    new = {(e.component, e.parameter): e for e in entries(design)}
    rows = []
    for key in list(old) + [k for k in new if k not in old]:
        a, b = old.get(key), new.get(key)
        if a is not None and b is not None and _same(a, b):
            continue
        rows.append((key[0], key[1], show(a), show(b)))
    return rows


def changes_section(base: Lab, designs: list[Lab], names: list[str]) -> Section:
    """One table per design: the parameters in which it differs from the base lab.

    Parameters
    ----------
    base : Lab
        The base lab.
    designs : list of Lab
        The designs.
    names : list of str
        Their short names, in the same order.

    Returns
    -------
    Section
        The "What each design changes" section.
    """
    sec = Section("changes")
    sec.blocks.append(Paragraph("Each design is the base lab with the parts below added, removed or "
                                "changed; every other parameter is the same."))
    for d, name in zip(designs, names, strict=True):
        rows = changes_rows(base, d)
        if rows:
            sec.blocks.append(Table(f"{name}: {d.name}", ("component", "parameter", "base lab", "design"),
                                    tuple(rows)))
        else:
            sec.blocks.append(Paragraph(f"{name}: {d.name} has the same parameters as the base lab."))
    return sec
