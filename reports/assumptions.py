"""What the models assume and what was calibrated, read from the code and the lab file themselves.

The modelling choices are the module docstrings of the component models
(:mod:`linhydro.components`) and the list in :mod:`nonlinear.model` of what the time-domain model
adds; quoting them keeps the report in step with the code.  What was calibrated is the lab
file's ``[[choice]]`` tables whose parameter says "calibrated".
"""

from __future__ import annotations

import inspect
import re
from collections.abc import Mapping
from types import ModuleType
from typing import Any

import nonlinear.kernel
import nonlinear.model
from linhydro.components import accumulator, line, loadframe, orifice, pump, volume
from linhydro.lab import Lab
from reports.document import Bullets, Paragraph, Preformatted, Section, Subheading, Table

__all__ = ["plain", "docstring_bullets", "assumptions_section", "calibration_section", "choices_section",
           "calibrated_choices", "defaults_table"]


def plain(rst: str) -> str:
    """reStructuredText roles and literals as plain text (``:func:`x``` -> ``x``, ````a```` -> ``a``)."""
    text = re.sub(r":\w+:`~?([^`]+)`", r"\1", rst)
    text = text.replace("``", "").replace("::", ":")
    return re.sub(r"\*([^*\s][^*]*)\*", r"\1", text)


def docstring_bullets(doc: str, after: str) -> list[str]:
    """The ``* `` bullets of ``doc`` that follow the line containing ``after``, joined per item.

    Parameters
    ----------
    doc : str
        A docstring (``inspect.getdoc``).
    after : str
        Text of the line the list follows (``"Where the nonlinear model needs"``).

    Returns
    -------
    list of str
        One plain-text item per bullet; empty if ``after`` is not found.
    """
    lines = doc.splitlines()
    start = next((i for i, ln in enumerate(lines) if after in ln), None)
    if start is None:
        return []
    items: list[str] = []
    for ln in lines[start + 1:]:
        s = ln.strip()
        if s.startswith("* "):
            items.append(s[2:])
        elif s and items and ln.startswith("  "):
            items[-1] += " " + s
        elif items and not s:
            break
    return [plain(i) for i in items]


def _module_doc(mod: ModuleType) -> tuple[str, str]:
    doc = inspect.getdoc(mod) or ""
    head, _, body = doc.partition("\n\n")
    return plain(head.strip()), plain(body.strip())


def _components_present(lab: Lab) -> list[ModuleType]:
    mods: list[ModuleType] = [pump]
    if lab.lines:
        mods.append(line)
    if lab.orifices:
        mods.append(orifice)
    if lab.accumulators:
        mods.append(accumulator)
    mods += [volume, loadframe]
    return mods


def defaults_table(lab: Lab) -> Table:
    """Every value the lab file did not state, with its source (:func:`linhydro.analysis.assumed_defaults`).

    Parameters
    ----------
    lab : Lab
        The lab (read from its file's tables).

    Returns
    -------
    Table
        One row per (parameter, value), the components that take it, its role and source.
    """
    from linhydro.analysis import assumed_defaults

    groups: dict[tuple[str, str, str, str], list[str]] = {}
    for d in assumed_defaults(lab):
        key = (f"{d['section']}.{d['parameter']}", str(d["value"]), d["role"], d["source"])
        groups.setdefault(key, []).append(d["component"])
    order = {"assumed": 0, "derived": 1, "off": 2}
    rows = tuple((name, value, ", ".join(c for c in comps if c) or "-", role, source)
                 for (name, value, role, source), comps in sorted(groups.items(), key=lambda kv: order[kv[0][2]]))
    return Table("Defaults the lab file did not state", ("parameter", "value", "components", "role", "source"),
                 rows, note="assumed: a number standing in for a property of the lab (state yours to replace it); "
                            "derived: computed from the rest of the lab; off: 0 or none, the effect left out. "
                            "linhydro analyze prints the same list.")


def assumptions_section(lab: Lab) -> Section:
    """Each component's model as its module states it, then the nonlinear model's own choices.

    Parameters
    ----------
    lab : Lab
        The base lab; only the kinds of component it has are described.

    Returns
    -------
    Section
        The "Modelling assumptions" section.
    """
    sec = Section("assumptions", [Paragraph(
        "Quoted from the models' own documentation, so that this list is the code's. The linear analysis "
        "uses each component's linear form at the operating point; the time-domain runs use the same "
        "components' nonlinear equations.")])
    sec.blocks.append(defaults_table(lab))
    for mod in _components_present(lab):
        head, body = _module_doc(mod)
        sec.blocks.append(Subheading(head))
        if body:
            sec.blocks.append(Preformatted(body))
    sec.blocks.append(Subheading("The time-domain model"))
    bullets = docstring_bullets(inspect.getdoc(nonlinear.model) or "", "Where the nonlinear model needs")
    if bullets:
        sec.blocks.append(Paragraph("Where the nonlinear model needs what the linear one does not:"))
        sec.blocks.append(Bullets(tuple(bullets)))
    eqs = docstring_bullets(inspect.getdoc(nonlinear.kernel) or "", "Equations")
    if eqs:
        sec.blocks.append(Paragraph("Its equations:"))
        sec.blocks.append(Bullets(tuple(eqs)))
    return sec


def _choice_rows(choices: list[Mapping[str, Any]]) -> tuple[tuple[str, ...], ...]:
    return tuple((str(c.get("parameter", "")), str(c.get("seed", "")), str(c.get("chosen", "")),
                  str(c.get("reason", ""))) for c in choices)


def choices_section(lab: Lab) -> Section:
    """The lab file's ``[[choice]]`` tables: where the seed disagrees with itself, and what was chosen.

    Parameters
    ----------
    lab : Lab
        A lab with ``choices``.

    Returns
    -------
    Section
        One table: parameter, what the seed says, what was chosen, why.
    """
    return Section("choices", [
        Paragraph("Where the seed gives two values for one quantity, or none, the lab file records what it "
                  "chose and why. The audit below is the evidence for most of these."),
        Table(f"Choices recorded in {lab.name}", ("parameter", "the seed says", "chosen", "why"),
              _choice_rows(list(lab.choices))),
    ])


def calibrated_choices(lab: Lab) -> list[Mapping[str, Any]]:
    """The choices whose parameter says it was calibrated."""
    return [c for c in lab.choices if "calibrated" in str(c.get("parameter", "")).lower()]


def calibration_section(lab: Lab) -> Section:
    """What was fitted to data rather than taken from the seed or a datasheet.

    Parameters
    ----------
    lab : Lab
        The base lab; its choices whose parameter says "calibrated" are listed.

    Returns
    -------
    Section
        A table of the calibrated parameters, or a sentence saying there are none.
    """
    cal = calibrated_choices(lab)
    if not cal:
        return Section("calibration", [Paragraph("Nothing in this lab file is marked as calibrated: every value "
                                                 "is as given, or a recorded choice.")])
    return Section("calibration", [
        Paragraph(f"{len(cal)} parameter{'s were' if len(cal) > 1 else ' was'} calibrated; everything else is "
                  "as given or a recorded choice."),
        Table("Calibrated parameters", ("parameter", "the seed says", "chosen", "how"), _choice_rows(cal)),
    ])
