"""What each design costs: the catalogue price of the parts it adds to the base lab.

:func:`designer.catalogue.design_cost`: every accumulator and orifice of the design that is not the
base lab's own part is paid for at catalogue price; an owned part is one at the same place with the
same size (and an accumulator's precharge), whatever it is called.  The seed's Table 3.2 charges
for renamed owned parts too (its case 3A).
"""

from __future__ import annotations

from typing import Any

from designer.catalogue import Catalogue, design_cost, load_catalogue
from linhydro.errors import LabError
from reports.cases import Case
from reports.document import Paragraph, Section, Table
from reports.formatting import DASH, si_and_us

__all__ = ["costs_of", "cost_section", "dollars"]


def dollars(x: float | None) -> str:
    """``$2,400``; a dash for None."""
    return DASH if x is None else f"${x:,.0f}"


def costs_of(cases: list[Case], catalogue: Catalogue | None = None) -> dict[str, dict[str, Any]]:
    """Cost every design against the base lab.

    Parameters
    ----------
    cases : list of Case
        The base lab first, then the designs.
    catalogue : Catalogue, optional
        Parts and prices; the built-in catalogue by default.

    Returns
    -------
    dict
        Design name -> :func:`designer.catalogue.design_cost` result (``total``, ``parts``), or
        ``{"error": sentence}`` where a part is not in the catalogue.
    """
    cat = catalogue or load_catalogue()
    base = cases[0].lab
    out: dict[str, dict[str, Any]] = {}
    for c in cases[1:]:
        try:
            out[c.name] = design_cost(c.lab, base, cat)
        except LabError as exc:
            out[c.name] = {"error": str(exc)}
    return out


def cost_section(cases: list[Case], costs: dict[str, dict[str, Any]], catalogue_path: str | None = None) -> Section:
    """Parts and totals of each design, with the seed's Table 3.2 cost beside where it has one.

    Parameters
    ----------
    cases : list of Case
        The base lab first, then the designs.
    costs : dict
        :func:`costs_of` of ``cases``.
    catalogue_path : str, optional
        The user's catalogue file the costs came from; None for the built-in one.

    Returns
    -------
    Section
        The "Cost comparison" section.
    """
    from nonlinear.seed_reference import SEED_RESULTS

    sec = Section("cost")
    designs = cases[1:]
    if not designs:
        sec.blocks.append(Paragraph("No design to cost: the report has only the base lab."))
        return sec
    source = (f"the catalogue {catalogue_path}" if catalogue_path
              else "the built-in catalogue, which starts from the seed's prices")
    sec.blocks.append(Paragraph(
        f"Installed cost of the parts each design adds to {cases[0].name} ({source}). Parts the base lab "
        "already has (same node, size and precharge, whatever their names) cost nothing; a design that replaces "
        "an accumulator by a larger one pays for the new one in full, as the seed's Table 3.2 does."))
    totals, parts = [], []
    for c in designs:
        cost = costs[c.name]
        seed = SEED_RESULTS.get(c.seed_key or "", {}).get("cost")
        if "error" in cost:
            totals.append((c.name, "not costed: " + cost["error"], dollars(seed)))
            continue
        totals.append((c.name, dollars(cost["total"]), dollars(seed)))
        for p in cost["parts"]:
            size = si_and_us(p["size"], "volume" if p["kind"] == "accumulator" else "length")
            parts.append((c.name, p["kind"], p["name"], size, dollars(p["cost"])))
    sec.blocks.append(Table("Cost of each design", ("design", "ours", "seed (Table 3.2)"), tuple(totals)))
    if parts:
        sec.blocks.append(Table("Parts added", ("design", "part", "name", "size", "cost"), tuple(parts)))
    return sec
