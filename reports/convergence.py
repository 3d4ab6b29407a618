"""A short convergence note: the base lab's measures at a loose and at the working solver tolerance.

The report's time-domain results are run at ``rtol = 1e-5`` (:func:`nonlinear.check.run_check`'s
default); this module runs the base lab once more at ``1e-3`` and shows how far each measure
moves.  ``python benchmarks/bench_convergence.py`` carries the full study (1e-3 ... 1e-8).
"""

from __future__ import annotations

import time

from linhydro.errors import LabError
from nonlinear.check import run_check
from reports.cases import Case
from reports.document import Paragraph, Section, Table
from reports.formatting import DASH, si_and_us
from reports.seed_tables import MEASURES, our_measures

__all__ = ["LOOSE_RTOL", "convergence_section"]

LOOSE_RTOL = 1e-3

_KIND = {"ripple_lf2": "pressure", "peak_pressure": "pressure", "min_pressure": "pressure",
         "error_min": "percent", "error_max": "percent", "settling_time": "time", "peak_pump_flow": "flow"}


def _show(value: float | None, kind: str) -> str:
    if value is None:
        return DASH
    if kind == "percent":
        return f"{value:+.3f} %"
    if kind == "time":
        return f"{value:.4g} s"
    return si_and_us(value, kind, 5)


def _label(key: str) -> str:
    if key == "error_min":
        return "tracking error, min [%]"
    if key == "error_max":
        return "tracking error, max [%]"
    return MEASURES[key][0]


def convergence_section(base: Case) -> Section:
    """The base lab's measures at the report's rtol (1e-5) and at 1e-3, and their relative difference.

    Parameters
    ----------
    base : Case
        The base lab's case, with its time-domain run (else the section says there is none).

    Returns
    -------
    Section
        A sentence with the largest difference and a table of every measure.
    """
    sec = Section("convergence")
    if base.check is None:
        sec.blocks.append(Paragraph(f"No time-domain run of {base.name}: {base.check_error}"))
        return sec
    fine_rtol = base.check["rtol"]
    t0 = time.perf_counter()
    try:
        loose, _ = run_check(base.lab, rtol=LOOSE_RTOL)
    except LabError as exc:
        sec.blocks.append(Paragraph(f"The run at rtol {LOOSE_RTOL:g} failed: {exc}"))
        return sec
    base.timings["convergence"] = time.perf_counter() - t0
    a, b = our_measures(base.check), our_measures(loose)
    rows, worst = [], 0.0
    for key, kind in _KIND.items():
        va, vb = a[key], b[key]
        if va is None or vb is None or va == 0:
            diff = DASH
        else:
            rel = abs(vb - va) / abs(va)
            worst = max(worst, rel)
            diff = f"{100 * rel:.3g}"
        rows.append((_label(key), _show(va, kind), _show(vb, kind), diff))
    walls = (base.check["solver"]["wall_time_s"], loose["solver"]["wall_time_s"])
    sec.blocks.append(Paragraph(
        f"The time-domain results above are integrated with {base.check['solver']['method']} at rtol "
        f"{fine_rtol:g}. Run again at rtol "
        f"{LOOSE_RTOL:g}, the base lab's measures move by at most {100 * worst:.3g} %"
        + (" -- the results do not depend on the solver tolerance at the precision reported."
           if worst < 0.01 else "; read them to that precision.")
        + f" Wall time {walls[0]:.2f} s and {walls[1]:.2f} s for {base.check['t_end']:g} s simulated. "
        "The full study (rtol 1e-3 to 1e-8) is benchmarks/bench_convergence.py."))
    sec.blocks.append(Table(f"{base.name}: measures at two solver tolerances",
                            ("measure", f"rtol {fine_rtol:g}", f"rtol {LOOSE_RTOL:g}", "relative difference [%]"),
                            tuple(rows)))
    return sec
