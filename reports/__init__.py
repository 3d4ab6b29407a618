"""HTML and PDF reports of a lab's crosstalk and the designs that mitigate it.

``build_report(lab, designs, out_dir)`` writes ``report.html`` (self-contained) and
``report.pdf`` (printed from the same HTML by WeasyPrint).

The names are imported when first used (PEP 562): ``reports.build`` imports matplotlib, the
network and the nonlinear checker, which a submodule such as ``reports.pdf`` does not need.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from linhydro.lazy import lazy_exports

if TYPE_CHECKING:
    from reports.build import FILE_NAMES, FORMATS, build_report, section_titles
    from reports.document import SECTION_TITLES

__all__ = ["build_report", "section_titles", "SECTION_TITLES", "FORMATS", "FILE_NAMES"]

#: the module each public name lives in
_HOME = {"build_report": "reports.build", "section_titles": "reports.build", "FORMATS": "reports.build",
         "FILE_NAMES": "reports.build", "SECTION_TITLES": "reports.document"}


__getattr__, __dir__ = lazy_exports(__name__, _HOME, globals(), __all__)
