"""Bode plots of the crosstalk paths of each lab, with its filters' cutoffs marked.

Two paths per lab, from the disturber (the loadframe that steps) to the disturbed one (the one
that tracks a sine): ``disturber.command -> disturbed.error`` (how much of one loadframe's
command shows up as the other's position error, m/m) and ``disturber.demand ->
disturbed.pressure`` (the transfer impedance of the network between the two supply nodes,
Pa s/m^3).  The plots are :func:`linhydro.plotting.bode_figure`'s, embedded as PNG.

A path the linear model carries nothing on (its gain stays below ``NEGLIGIBLE`` of the matching
direct path over the whole band) is not drawn: a plot of numerical noise at -500 dB would
mislead.  The report says why instead.
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from linhydro.plotting import bode_figure
from reports.cases import Case
from reports.document import Figure, Paragraph, Section, Subheading
from reports.formatting import png_data_uri, si_and_us

__all__ = ["CrosstalkPath", "crosstalk_paths", "cutoff_markers", "bode_section", "NEGLIGIBLE"]

#: A cross path whose gain stays below this fraction of the direct path's is "no coupling".
NEGLIGIBLE = 1e-9


@dataclass(frozen=True)
class CrosstalkPath:
    """One crosstalk path and the direct path its size is judged against."""

    src: str
    dst: str
    direct_src: str
    direct_dst: str
    meaning: str
    unit: str


def crosstalk_paths(case: Case) -> list[CrosstalkPath]:
    """The two crosstalk paths of a case.

    Parameters
    ----------
    case : Case
        An analysed lab.

    Returns
    -------
    list of CrosstalkPath
        Disturber command -> disturbed error, disturber demand -> disturbed pressure; empty if the
        lab has fewer than two loadframes.
    """
    d, v = case.roles.disturber, case.roles.disturbed
    if d is None or v is None:
        return []
    return [
        CrosstalkPath(f"{d}.command", f"{v}.error", f"{v}.command", f"{v}.error",
              f"{v}'s position error per metre of {d}'s position command", "m/m"),
        CrosstalkPath(f"{d}.demand", f"{v}.pressure", f"{d}.demand", f"{d}.pressure",
              f"supply pressure at {v} per unit of flow drawn at {d} (transfer impedance)", "Pa\u00b7s/m\u00b3"),
    ]


def cutoff_markers(case: Case) -> list[tuple[str, float]]:
    """(label, Hz) of each filter's -3 dB cutoffs (gas-law and seed C) and the ripple frequency.

    Parameters
    ----------
    case : Case
        An analysed lab.

    Returns
    -------
    list of (str, float)
        Markers for :func:`linhydro.plotting.bode_figure`.  Filters with the same cutoff (one per
        loadframe, sized alike) are marked once.
    """
    marks: list[tuple[str, float]] = []
    for flt in case.analysis["filters"]:
        for key, label in (("isolated_gas", "gas"), ("isolated_seed", "V/\u03b2")):
            fc = (flt.get(key) or {}).get("cutoff_3db_hz")
            if fc is None or not math.isfinite(fc):
                continue
            text = f"fc {label}"
            if not any(lab == text and math.isclose(f, fc, rel_tol=0.02) for lab, f in marks):
                marks.append((text, fc))
    f_r = case.analysis["settings"]["ripple_frequency_hz"]
    if f_r:
        marks.append(("ripple", f_r))
    return marks


def _gain(case: Case, src: str, dst: str, f: np.ndarray) -> np.ndarray:
    return np.abs(case.network.response(f, [src], [dst])[0, 0])


def _negligible_note(case: Case, p: CrosstalkPath, f_lo: float, f_hi: float) -> str:
    d = case.lab.loadframe(case.roles.disturber)
    why = ""
    if d.v0() == 0.0 and p.src.endswith(".command"):
        why = (f" {d.name} works at null in the linear model (its command has no mean velocity). The "
               "crosstalk of a step is a large-signal effect; the time traces below show it.")
    return (f"{case.name}: {p.src} \u2192 {p.dst} is not drawn: the linear model carries no coupling on it "
            f"(|H| stays below {NEGLIGIBLE:g} of {p.direct_src} \u2192 {p.direct_dst} from {f_lo:g} to "
            f"{f_hi:g} Hz).{why}")


def _caption(case: Case, p: CrosstalkPath, marks: list[tuple[str, float]]) -> str:
    f_r = case.analysis["settings"]["ripple_frequency_hz"]
    text = f"{case.name}: {p.src} \u2192 {p.dst}, {p.meaning}; magnitude in dB of the SI ratio ({p.unit})."
    if f_r:
        h = float(_gain(case, p.src, p.dst, np.array([f_r]))[0])
        if p.unit == "m/m":
            text += f" At the {f_r:g} Hz ripple: {20 * math.log10(h):.1f} dB."
        else:
            text += f" At the {f_r:g} Hz ripple: {si_and_us(h, 'resistance', 3)}."
    cut = [f"{f:.3g} Hz" + (" with the gas-law C" if "gas" in lab else " with the seed's C = V/\u03b2")
           for lab, f in marks if lab != "ripple"]
    kinds = sorted({flt["kind"] for flt in case.analysis["filters"]})
    none = (" Close-coupled accumulation only, so no RC cutoff" if kinds == ["close-coupled"]
            else " No RC filter, so no cutoff")
    text += (" Marked: the filters' -3 dB cutoffs, " + ", ".join(cut)) if cut else none
    text += f"; the ripple frequency, {f_r:g} Hz." if f_r else "."
    text += " Solid: exact distributed lines; dashed: the lumped R-L-C lines."
    return text


def bode_section(cases: list[Case]) -> Section:
    """Bode plots of both crosstalk paths for the base lab and each design.

    Parameters
    ----------
    cases : list of Case
        The base lab first, then the designs.

    Returns
    -------
    Section
        One figure per lab and path (a sentence instead for a path with no linear coupling).
    """
    sec = Section("bode")
    sec.blocks.append(Paragraph(
        "Small-signal frequency responses at each lab's operating point. A filter at the disturbed "
        "loadframe shows as a lower transfer impedance above its cutoff: the flow ripple one loadframe "
        "draws then makes less pressure ripple at the other. The seed's convention C = V/beta puts the "
        "cutoff far higher than the gas-charged accumulator's own compliance does; both are marked."))
    with tempfile.TemporaryDirectory(prefix="linhydro-report-") as tmp:
        for case in cases:
            sec.blocks.append(Subheading(f"{case.name}: {case.lab.name}"))
            paths = crosstalk_paths(case)
            if not paths:
                sec.blocks.append(Paragraph(f"{case.name} has fewer than two loadframes: no crosstalk path."))
                continue
            f_lo, f_hi = case.lab.analysis.min_frequency, case.lab.analysis.max_frequency
            probe = np.logspace(math.log10(f_lo), math.log10(f_hi), 60)
            marks = cutoff_markers(case)
            for i, p in enumerate(paths):
                cross = _gain(case, p.src, p.dst, probe).max()
                direct = _gain(case, p.direct_src, p.direct_dst, probe).max()
                if not cross > NEGLIGIBLE * direct:
                    sec.blocks.append(Paragraph(_negligible_note(case, p, f_lo, f_hi)))
                    continue
                out = Path(tmp) / f"bode_{id(case)}_{i}.png"
                bode_figure(case.network, p.src, p.dst, out, marks, f_lo, f_hi)
                sec.blocks.append(Figure(png_data_uri(out.read_bytes()), _caption(case, p, marks),
                                         f"Bode plot of {p.src} to {p.dst} for {case.name}"))
    return sec
