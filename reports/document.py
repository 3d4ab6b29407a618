"""The report as data: sections made of paragraphs, tables, figures and lists.

Every content module (:mod:`reports.parameters`, :mod:`reports.bode` ...) returns
:class:`Section` objects built from these blocks; the HTML template renders each block by its
``kind``, and the PDF is printed from that same HTML.  Text in a block is plain text: the
template escapes it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

__all__ = ["Paragraph", "Table", "Figure", "Bullets", "Subheading", "Preformatted", "Block", "Section",
           "SECTION_TITLES", "NEUTRAL_TITLES", "title_of"]

#: Section key -> heading, in the order of the report.  Sections that do not apply to a lab are
#: left out (see :func:`reports.build.section_titles`).
SECTION_TITLES: dict[str, str] = {
    "glance": "At a glance",
    "lab": "The lab and the designs compared",
    "parameters": "Lab parameters",
    "choices": "Where the seed disagrees with itself",
    "changes": "What each design changes",
    "bode": "Crosstalk paths: Bode plots",
    "linear": "Linear summary",
    "traces": "Time traces: baseline against each design",
    "seed_results": "Results in the form of the seed's Tables 3.1-3.2",
    "seed_filters": "Filters in the form of the seed's Table 3.3",
    "cost": "Cost comparison",
    "audit": "Audit of the seed's numbers",
    "convergence": "Convergence of the time-domain runs",
    "assumptions": "Modelling assumptions",
    "calibration": "What was calibrated",
}


#: Headings for a lab that is not one of the seed's (its file does not say ``reference = "seed"``):
#: the seed's table numbers mean nothing to its readers.
NEUTRAL_TITLES: dict[str, str] = {
    "choices": "What the lab file chose, and why",
    "seed_results": "Results of every case",
    "seed_filters": "Filters: resistance, capacitance and cutoffs",
}


def title_of(key: str, seed: bool = True) -> str:
    """A section's heading: the seed's wording for a seed lab, a neutral one otherwise."""
    return SECTION_TITLES[key] if seed else NEUTRAL_TITLES.get(key, SECTION_TITLES[key])


@dataclass(frozen=True)
class Paragraph:
    """A paragraph of plain text."""

    text: str
    kind: ClassVar[str] = "paragraph"


@dataclass(frozen=True)
class Table:
    """A table of text cells.

    Parameters
    ----------
    caption : str
        Shown above the table.
    header : tuple of str
        Column headings.
    rows : tuple of tuple of str
        Cells, one tuple per row, each as long as ``header``.
    note : str
        Shown below the table (units, sources, what a dash means).
    """

    caption: str
    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    note: str = ""
    kind: ClassVar[str] = "table"

    def __post_init__(self) -> None:
        for r in self.rows:
            if len(r) != len(self.header):
                raise ValueError(f"table {self.caption!r}: a row has {len(r)} cells for {len(self.header)} columns")


@dataclass(frozen=True)
class Figure:
    """An image embedded as a ``data:`` URI, with its caption (``tall``: may fill a printed page)."""

    uri: str
    caption: str
    alt: str
    tall: bool = False
    kind: ClassVar[str] = "figure"

    def __post_init__(self) -> None:
        if not self.uri.startswith("data:image/"):
            raise ValueError("a report figure must be embedded as a data:image/ URI")


@dataclass(frozen=True)
class Bullets:
    """A bulleted list of plain-text items."""

    items: tuple[str, ...]
    kind: ClassVar[str] = "bullets"


@dataclass(frozen=True)
class Subheading:
    """A heading inside a section (one lab or design)."""

    text: str
    kind: ClassVar[str] = "subheading"


@dataclass(frozen=True)
class Preformatted:
    """Text shown as written, in a fixed-width font (equations of a docstring)."""

    text: str
    kind: ClassVar[str] = "pre"


Block = Paragraph | Table | Figure | Bullets | Subheading | Preformatted


@dataclass
class Section:
    """One numbered section of the report."""

    key: str
    blocks: list[Block] = field(default_factory=list)
    number: int = 0
    seed: bool = True               # a report of one of the seed's labs: the seed's table names in headings

    @property
    def title(self) -> str:
        """The heading text (without its number)."""
        return title_of(self.key, self.seed)

    @property
    def anchor(self) -> str:
        """The fragment id of the heading, for the table of contents."""
        return f"sec-{self.key}"
