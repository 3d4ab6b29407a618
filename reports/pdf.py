"""The report's PDF: WeasyPrint prints the same HTML the browser shows.

One template serves both outputs, so the PDF cannot drift from the HTML.  WeasyPrint lays out
the page with the stylesheet's ``@page`` rules (A4, page numbers), repeats table headings on
each page, and keeps figures whole.  It is given a URL fetcher that allows only ``data:`` URIs,
so printing never touches the network or the file system.

WeasyPrint needs the Pango text library (Debian: ``libpango-1.0-0``, ``libpangoft2-1.0-0``);
it is imported only when a PDF is asked for, so the HTML report works without it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

__all__ = ["write_pdf", "check_available"]


def _weasyprint() -> tuple[Any, Any]:
    try:
        import weasyprint
        from weasyprint.urls import URLFetcher
    except (ImportError, OSError) as exc:  # OSError: the Pango shared library is missing
        raise RuntimeError(
            "writing the PDF needs WeasyPrint and the Pango library (pip install weasyprint; Debian: "
            f"apt-get install libpango-1.0-0 libpangoft2-1.0-0); {exc}") from exc
    return weasyprint, URLFetcher


def check_available() -> None:
    """Raise RuntimeError now, before any work, if a PDF could not be written."""
    _weasyprint()


def write_pdf(html: str, out: Path) -> None:
    """Print ``html`` to the PDF file ``out``.

    Parameters
    ----------
    html : str
        A self-contained HTML document (figures as ``data:`` URIs).
    out : Path
        The PDF to write.

    Raises
    ------
    RuntimeError
        WeasyPrint or the Pango library it needs is not installed.
    """
    weasyprint, URLFetcher = _weasyprint()
    fetcher = URLFetcher(allowed_protocols={"data"}, fail_on_errors=True)
    weasyprint.HTML(string=html, url_fetcher=fetcher).write_pdf(str(out))
