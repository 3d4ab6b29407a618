"""HTML and PDF reports of a lab's crosstalk and the designs that mitigate it.

``build_report(lab, designs, out_dir)`` writes ``report.html`` (self-contained) and
``report.pdf`` (printed from the same HTML by WeasyPrint).
"""

from reports.build import FILE_NAMES, FORMATS, build_report, section_titles
from reports.document import SECTION_TITLES

__all__ = ["build_report", "section_titles", "SECTION_TITLES", "FORMATS", "FILE_NAMES"]
