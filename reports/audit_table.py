"""The audit of the seed's numbers (:func:`linhydro.audit.audit_seed`) as report tables.

Shown for labs that say ``reference = "seed"`` in their ``[lab]`` table: every value the seed
prints, recomputed from its own formulas, with whether the two agree within the printed rounding.
"""

from __future__ import annotations

from linhydro import audit
from linhydro.lab import Lab
from reports.document import Bullets, Paragraph, Section, Table
from reports.formatting import pretty_unit, si_and_us

__all__ = ["applies", "audit_section"]

_KIND = {"Pa": "pressure", "m^3/s": "flow", "m^3": "volume", "m": "length", "m^2": "area", "Hz": "frequency",
         "Pa*s/m^3": "resistance", "m^3/Pa": "capacitance"}


def applies(lab: Lab) -> bool:
    """Whether the lab is the seed's (its ``[lab]`` table says ``reference = "seed"``)."""
    return lab.raw.get("lab", {}).get("reference") == "seed"


def _show(value: float, unit: str) -> str:
    if unit == "USD":
        return f"${value:,.0f}"
    kind = _KIND.get(unit)
    if kind:
        return si_and_us(value, kind, 4)
    return f"{value:.4g} {pretty_unit(unit)}".strip()


def audit_section() -> Section:
    """Every audited value in one table, then the notes of those that disagree.

    Returns
    -------
    Section
        The "Audit of the seed's numbers" section, from :func:`linhydro.audit.audit_seed`.
    """
    items = audit.audit_seed()
    s = audit.summary(items)
    rows = tuple((it.key, it.where, it.quantity, it.seed_text, _show(it.seed_value, it.unit),
                  _show(it.recomputed, it.unit), f"{100 * it.rel_diff:+.2f}", f"{100 * it.tolerance:.2g}",
                  "yes" if it.consistent else "NO") for it in items)
    notes = tuple(f"{it.key} ({it.where}): {it.note}" for it in items if not it.consistent)
    sec = Section("audit", [
        Paragraph(f"The seed prints many values twice: a quantity in US units beside its SI conversion, a "
                  f"resistance beside the orifice that gives it, a cutoff beside its R and C. Each is "
                  f"recomputed here from the seed's own formulas and parameters. {s['consistent']} of "
                  f"{s['total']} printed values agree within their printed rounding (at least 0.5 %); "
                  f"{s['inconsistent']} do not. The lab files' choices (above) follow from these."),
        Table("The seed's printed values, recomputed",
              ("key", "where", "quantity", "as printed", "printed, SI", "recomputed", "diff [%]", "tol. [%]",
               "consistent"), rows,
              note="Tolerance: half a unit in the last printed digit, relative, or 0.5 %, whichever is larger."),
    ])
    if notes:
        sec.blocks.append(Paragraph("What the disagreements mean:"))
        sec.blocks.append(Bullets(notes))
    return sec
