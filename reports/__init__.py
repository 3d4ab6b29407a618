"""HTML and PDF reports of a lab's crosstalk and the designs that mitigate it.

``build_report(lab, designs, out_dir)`` writes ``report.html`` (self-contained) and
``report.pdf`` (printed from the same HTML by WeasyPrint).

The names are imported when first used (PEP 562): ``reports.build`` imports matplotlib, the
network and the nonlinear checker, which a submodule such as ``reports.pdf`` does not need.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from reports.build import FILE_NAMES, FORMATS, build_report, section_titles
    from reports.document import SECTION_TITLES

__all__ = ["build_report", "section_titles", "SECTION_TITLES", "FORMATS", "FILE_NAMES"]

#: the module each public name lives in
_HOME = {"build_report": "reports.build", "section_titles": "reports.build", "FORMATS": "reports.build",
         "FILE_NAMES": "reports.build", "SECTION_TITLES": "reports.document"}


def __getattr__(name: str) -> Any:
    if name in _HOME:
        value = getattr(import_module(_HOME[name]), name)
        globals()[name] = value            # later look-ups do not come here again
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
