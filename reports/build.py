"""``build_report``: the crosstalk report of a lab and its candidate designs, as HTML and PDF.

The lab and each design are analysed once (:mod:`reports.cases`), each section is built from
those results by its own module, and the sections are rendered to one self-contained HTML page
(:mod:`reports.html`), which WeasyPrint then prints to PDF (:mod:`reports.pdf`).
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from threadpoolctl import threadpool_limits

from designer.catalogue import Catalogue
from linhydro.errors import LabError
from linhydro.lab import Lab
from reports.assumptions import assumptions_section, calibration_section, choices_section
from reports.audit_table import applies as audit_applies
from reports.audit_table import audit_section
from reports.bode import bode_section
from reports.cases import prepare_cases, short_name
from reports.convergence import convergence_section
from reports.costs import cost_section, costs_of
from reports.document import SECTION_TITLES, Section, title_of
from reports.html import render_html
from reports.linear_summary import linear_section
from reports.overview import glance_section, lab_section
from reports.parameters import changes_section, parameters_section
from reports.pdf import check_available as check_pdf_available
from reports.pdf import write_pdf
from reports.seed_tables import seed_filters_section, seed_results_section
from reports.traces import traces_section

__all__ = ["build_report", "section_titles", "FORMATS", "FILE_NAMES"]

log = logging.getLogger(__name__)

FORMATS = ("html", "pdf")
FILE_NAMES = {"html": "report.html", "pdf": "report.pdf"}
BLAS_THREADS = 1


def _section_keys(lab: Lab, designs: Sequence[Lab] = ()) -> list[str]:
    keys = list(SECTION_TITLES)
    if not lab.choices:
        keys.remove("choices")
    if not designs:
        keys.remove("changes")
    if not audit_applies(lab):
        keys.remove("audit")
    return keys


def section_titles(lab: Lab, designs: Sequence[Lab] = ()) -> list[str]:
    """The headings a report of ``lab`` has, in order (without their numbers).

    The choices section needs ``lab.choices``, the design-changes section at least one design and the
    audit a lab that says ``reference = "seed"``; every other section is always there.  Headings that
    name the seed's tables are the seed labs' only; another lab's read neutrally
    (:data:`reports.document.NEUTRAL_TITLES`).
    """
    seed = audit_applies(lab)
    return [title_of(k, seed) for k in _section_keys(lab, designs)]


def _check_arguments(lab: Lab, designs: Sequence[Lab], formats: Sequence[str]) -> tuple[str, ...]:
    if not isinstance(lab, Lab):
        raise LabError("lab", f"expected a Lab (linhydro.lab.load_lab), got {type(lab).__name__}.")
    for i, d in enumerate(designs):
        if not isinstance(d, Lab):
            raise LabError(f"designs[{i}]", f"expected a Lab (linhydro.lab.load_lab), got {type(d).__name__}.")
    fmts = tuple(dict.fromkeys(str(f).lower() for f in formats))
    if not fmts:
        raise LabError("formats", "is empty; ask for \"html\", \"pdf\" or both.")
    bad = [f for f in fmts if f not in FORMATS]
    if bad:
        raise LabError("formats", f"{', '.join(bad)} is not a report format; the formats are html and pdf.")
    return fmts


def _targets(out_dir: Path, fmts: tuple[str, ...], overwrite: bool) -> dict[str, Path]:
    if out_dir.exists() and not out_dir.is_dir():
        raise LabError(str(out_dir), "exists and is not a directory; give a directory for the report.")
    targets = {f: out_dir / FILE_NAMES[f] for f in fmts}
    existing = [str(p) for p in targets.values() if p.exists()]
    if existing and not overwrite:
        raise LabError(str(out_dir), f"already holds {', '.join(existing)}; refusing to overwrite it "
                       "(pass overwrite=True, or --overwrite on the command line, to replace it).")
    return targets


def _write_text(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".part")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def _sections(lab: Lab, designs: list[Lab], run_nonlinear: bool, catalogue: Catalogue | None = None,
              progress: bool = False, files: int = 1) -> tuple[list[Section], dict[str, float], Any]:
    """The sections, their timings and the progress bar, left open for the ``files`` steps after them."""
    from tqdm import tqdm

    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    cases = prepare_cases(lab, designs, run_nonlinear, progress=progress)
    timings["analysis and runs"] = time.perf_counter() - t0
    bar = tqdm(total=len(_section_keys(lab, designs)) + files, desc="report: sections and files", unit="step",
               disable=not progress)
    costs = costs_of(cases, catalogue)
    names = [c.name for c in cases]
    steps = [
        ("glance", lambda: glance_section(cases, costs)),
        ("lab", lambda: lab_section(cases)),
        ("parameters", lambda: parameters_section(lab)),
        ("choices", lambda: choices_section(lab)),
        ("changes", lambda: changes_section(lab, designs, names[1:])),
        ("bode", lambda: bode_section(cases)),
        ("linear", lambda: linear_section(cases)),
        ("traces", lambda: traces_section(cases)),
        ("seed_results", lambda: seed_results_section(cases, costs)),
        ("seed_filters", lambda: seed_filters_section(cases)),
        ("cost", lambda: cost_section(cases, costs, catalogue.path if catalogue else None)),
        ("audit", audit_section),
        ("convergence", lambda: convergence_section(cases[0])),
        ("assumptions", lambda: assumptions_section(lab)),
        ("calibration", lambda: calibration_section(lab)),
    ]
    wanted = set(_section_keys(lab, designs))
    seed = audit_applies(lab)
    sections = []
    for key, make in steps:
        if key not in wanted:
            continue
        t0 = time.perf_counter()
        bar.set_postfix_str(key)
        sec = make()
        bar.update()
        sec.seed = seed
        sections.append(sec)
        timings[key] = time.perf_counter() - t0
    return sections, timings, bar


def build_report(lab: Lab, designs: list[Lab], out_dir: Path, formats: Sequence[str] = FORMATS,
                 overwrite: bool = False, run_nonlinear: bool = True, *,
                 catalogue: Catalogue | None = None, progress: bool = False) -> dict[str, Path]:
    """Write the crosstalk report of ``lab`` and its candidate ``designs``.

    Parameters
    ----------
    lab : Lab
        The lab as it is (the baseline the designs are compared and costed against).
    designs : list of Lab
        Candidate designs: the same lab with filters added or changed.  May be empty.
    out_dir : Path
        Directory for ``report.html`` and ``report.pdf``; created if missing.
    formats : sequence of {"html", "pdf"}
        Which files to write.  The PDF is printed from the same HTML.
    overwrite : bool
        Replace report files already in ``out_dir``; without it an existing file is refused
        before any work is done.
    run_nonlinear : bool
        Run the time-domain model of the baseline scenario for every lab (about 2-4 s each, plus one
        more run of the base lab for the convergence note).  Without it the time traces, the
        Tables 3.1-3.2 results and the convergence note say they were not run.
    catalogue : Catalogue, optional
        Parts and prices the designs are costed with (:func:`designer.catalogue.load_catalogue`);
        the built-in catalogue by default.
    progress : bool
        Show progress bars on stderr (tqdm): one step per lab analysed and run, then one per
        section (its figures), the HTML and the PDF.  The command line shows them on a terminal.

    Returns
    -------
    dict of str to Path
        Format -> file written.

    Raises
    ------
    LabError
        Bad arguments, or a report file exists and ``overwrite`` is False.
    RuntimeError
        A PDF was asked for and WeasyPrint (or the Pango library it needs) is missing; checked
        before any work is done.

    Notes
    -----
    The HTML is self-contained: figures are inline PNG ``data:`` URIs and the stylesheet is
    inlined; it refers to no other file and no web address.
    """
    designs = list(designs)
    fmts = _check_arguments(lab, designs, formats)
    if not lab.loadframes:
        raise LabError("lab", f"{lab.name!r} has no loadframes; the crosstalk report compares loadframes. For a "
                       "rig's measured data, `linhydro calibrate ... --report -o DIR` writes its report.")
    out_dir = Path(out_dir)
    targets = _targets(out_dir, fmts, overwrite)
    if "pdf" in fmts:
        check_pdf_available()
    out_dir.mkdir(parents=True, exist_ok=True)
    # One BLAS thread: the networks' many small solves gain nothing from more, and a multithreaded
    # OpenBLAS on a busy 2-core machine spins -- the lumped Bode response then takes 45 s, not 0.4 s.
    with threadpool_limits(limits=BLAS_THREADS, user_api="blas"):
        sections, timings, bar = _sections(lab, designs, run_nonlinear, catalogue, progress,
                                           files=1 + ("pdf" in targets))       # the HTML, the PDF
    try:
        written = _render(lab, designs, sections, targets, timings, bar)
    finally:
        bar.close()
    log.info("report timings [s]: %s", {k: round(v, 2) for k, v in timings.items()})
    return written


def _render(lab: Lab, designs: list[Lab], sections: list[Section], targets: dict[str, Path],
            timings: dict[str, float], bar: Any) -> dict[str, Path]:
    """Render the sections to HTML and print the PDF, one bar step each."""
    t0 = time.perf_counter()
    bar.set_postfix_str("html")
    subtitle = (f"Compared with {len(designs)} design{'s' if len(designs) != 1 else ''}: "
                + ", ".join(short_name(d) for d in designs)) if designs else "No design compared."
    html = render_html(lab.name, subtitle, sections)
    timings["html"] = time.perf_counter() - t0
    written: dict[str, Path] = {}
    if "html" in targets:
        _write_text(targets["html"], html)
        written["html"] = targets["html"]
    bar.update()
    if "pdf" in targets:
        bar.set_postfix_str("pdf")
        t0 = time.perf_counter()
        tmp = targets["pdf"].with_name(targets["pdf"].name + ".part")
        try:
            write_pdf(html, tmp)
            os.replace(tmp, targets["pdf"])
        finally:
            tmp.unlink(missing_ok=True)
        timings["pdf"] = time.perf_counter() - t0
        written["pdf"] = targets["pdf"]
        bar.update()
    return written
