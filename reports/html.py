"""The report's HTML: one self-contained page rendered from ``reports/templates/report.html.j2``
(or another template of that folder: the calibration report's ``calibration.html.j2``).

Jinja2 with autoescaping: every text of the document is escaped, and the figures arrive as
``data:`` URIs, the stylesheet inlined, so the page needs no other file and makes no request.
"""

from __future__ import annotations

import datetime as _dt
from importlib import metadata

from jinja2 import Environment, PackageLoader, StrictUndefined

from reports.document import Section

__all__ = ["render_html", "linhydro_version"]


def linhydro_version() -> str:
    """The installed linhydro's version, or ``"(not installed)"``."""
    try:
        return metadata.version("linhydro")
    except metadata.PackageNotFoundError:  # pragma: no cover - run from a bare source tree
        return "(not installed)"


def _environment() -> Environment:
    return Environment(loader=PackageLoader("reports", "templates"), autoescape=True,
                       undefined=StrictUndefined, trim_blocks=False, lstrip_blocks=False)


def render_html(title: str, subtitle: str, sections: list[Section], generated: _dt.date | None = None, *,
                template: str = "report.html.j2") -> str:
    """The whole report as one HTML document.

    Parameters
    ----------
    title, subtitle : str
        The heading and the line below it.
    sections : list of Section
        In order; each is numbered from 1 here.
    generated : date, optional
        The date shown (today by default).
    template : str
        The template in ``reports/templates`` to render (the crosstalk report's by default).

    Returns
    -------
    str
        The HTML text.
    """
    for i, s in enumerate(sections, start=1):
        s.number = i
    tpl = _environment().get_template(template)
    return tpl.render(title=title, subtitle=subtitle, sections=sections, version=linhydro_version(),
                      generated=(generated or _dt.date.today()).isoformat())
