"""Time traces of the nonlinear baseline run: the base lab against each design.

One figure per design (the base lab alone if there is none): the pressure at the HPU and at
each loadframe (and, behind a filter, at its line-side tap, dashed), the pump's and each
loadframe's flow, and the disturbed loadframe's position error, both the raw error r - x and the tracking error
the seed tabulates (the per-cycle amplitude error in % of the command amplitude,
:func:`nonlinear.measures.tracking_error_percent`).  Pressures in psi with MPa on the right axis, flows in
gpm with L/min on the right.
"""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure as MplFigure

from linhydro.filters import find_filters
from reports.cases import Case
from reports.document import Figure, Paragraph, Section
from reports.formatting import GPM, PSI, figure_data_uri

__all__ = ["traces_section", "traces_figure"]

_BASE_STYLE = {"color": "0.55", "lw": 0.7}
_DESIGN_STYLE = {"color": "tab:blue", "lw": 0.7}


def _taps(case: Case) -> dict[str, str]:
    """Loadframe -> line-side node of its filter, where that differs from its own node."""
    lab = case.lab
    return {f.loadframe: f.tap for f in find_filters(lab) if f.tap != lab.loadframe(f.loadframe).ports[0]}


def _window(case: Case) -> tuple[float, float]:
    rep = case.check
    assert rep is not None
    return max(0.0, rep["step_time"] - 0.5), rep["t_end"]


def _plot(ax: Axes, case: Case, signal: str, scale: float, style: dict[str, object], label: str,
          t0: float, ls: str = "-") -> None:
    sim = case.sim
    if sim is None or signal not in sim.signals:
        return
    keep = sim.t >= t0
    ax.plot(sim.t[keep], sim.signals[signal][keep] / scale, ls=ls, label=label, **style)


def _pressure_axis(ax: Axes) -> None:
    ax.set_ylabel("psi")
    sec = ax.secondary_yaxis("right", functions=(lambda p: p * PSI / 1e6, lambda m: m * 1e6 / PSI))
    sec.set_ylabel("MPa")


def _flow_axis(ax: Axes) -> None:
    ax.set_ylabel("gpm")
    sec = ax.secondary_yaxis("right", functions=(lambda q: q * GPM * 6e4, lambda lpm: lpm / (GPM * 6e4)))
    sec.set_ylabel("L/min")


def traces_figure(base: Case, design: Case | None) -> MplFigure:
    """The time traces of ``base`` (grey) against ``design`` (blue), or of ``base`` alone.

    Parameters
    ----------
    base : Case
        The base lab, with its time-domain run.
    design : Case or None
        A design with its run, or None.

    Returns
    -------
    matplotlib.figure.Figure
        Pressure and flow at the HPU and each loadframe, and the disturbed loadframe's error.
    """
    lab = base.lab
    lfs = [lf.name for lf in lab.loadframes]
    hpu = lab.pump.name
    disturbed = base.roles.disturbed or lfs[-1]
    n_rows = 2 + len(lfs)
    fig = MplFigure(figsize=(10, 2.1 * n_rows + 0.6))
    gs = fig.add_gridspec(n_rows, 2)
    t0, _ = _window(base)
    runs = [(base, _BASE_STYLE)] + ([(design, _DESIGN_STYLE)] if design is not None else [])
    rows = [(hpu, f"{hpu}.pressure", f"{hpu}.flow")] + [(n, f"{n}.pressure", f"{n}.flow") for n in lfs]
    first = None
    for i, (node, p_sig, q_sig) in enumerate(rows):
        axp = fig.add_subplot(gs[i, 0], sharex=first)
        first = first or axp
        axq = fig.add_subplot(gs[i, 1], sharex=first)
        for case, style in runs:
            _plot(axp, case, p_sig, PSI, style, f"{case.name}", t0)
            tap = _taps(case).get(node)
            if tap:
                _plot(axp, case, f"{tap}.pressure", PSI, style, f"{case.name}, line side ({tap})", t0, ls="--")
            _plot(axq, case, q_sig, GPM, style, case.name, t0)
        axp.set_title(f"pressure at {node}", fontsize=9)
        axq.set_title(f"{'pump delivery' if node == hpu else 'supply flow of ' + node}", fontsize=9)
        _pressure_axis(axp)
        _flow_axis(axq)
        axp.legend(fontsize=6, loc="lower right")
    axe = fig.add_subplot(gs[n_rows - 1, 0], sharex=first)
    axt = fig.add_subplot(gs[n_rows - 1, 1], sharex=first)
    for case, style in runs:
        _plot(axe, case, f"{disturbed}.error", 1e-3, style, case.name, t0)
        rep = case.check
        if rep is not None:
            tr = rep["measures"]["tracking"]
            t_mid, err = np.asarray(tr["t_mid"]), np.asarray(tr["error_percent"])
            keep = t_mid >= t0
            axt.plot(t_mid[keep], err[keep], marker=".", ms=3, label=case.name, **style)
    axe.set_title(f"position error r - x of {disturbed}", fontsize=9)
    axe.set_ylabel("mm")
    axe.set_xlabel("time [s]")
    axt.set_title(f"tracking error of {disturbed}: per-cycle amplitude, % of the command", fontsize=9)
    axt.set_ylabel("%")
    axt.set_xlabel("time [s]")
    axt.legend(fontsize=7, loc="upper right")
    for ax in fig.axes:
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=7)
    title = f"{base.name}" + (f" (grey) against {design.name} (blue)" if design is not None else "")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return fig


def traces_section(cases: list[Case]) -> Section:
    """One figure per design against the base lab (or the base lab alone).

    Parameters
    ----------
    cases : list of Case
        The base lab first, then the designs.

    Returns
    -------
    Section
        The "Time traces" section; a sentence for each lab without a time-domain run.
    """
    sec = Section("traces")
    base, designs = cases[0], cases[1:]
    if base.check is None:
        sec.blocks.append(Paragraph(f"No time-domain run of {base.name}: {base.check_error}"))
        return sec
    rep = base.check
    sec.blocks.append(Paragraph(
        f"The baseline scenario of the nonlinear model: {rep['disturber']} steps at {rep['step_time']:g} s, "
        f"{rep['disturbed']} tracks its {rep['sine_frequency']:g} Hz sine throughout; shown from "
        f"{_window(base)[0]:g} s to {rep['t_end']:g} s."))
    pairs: list[Case | None] = [d for d in designs if d.check is not None] or [None]
    for d in designs:
        if d.check is None:
            sec.blocks.append(Paragraph(f"No time-domain run of {d.name}: {d.check_error}"))
    for d in pairs:
        fig = traces_figure(base, d)
        other = f" against {d.name}" if d is not None else ""
        colours = f" (grey) against {d.name} (blue)" if d is not None else ""
        sec.blocks.append(Figure(figure_data_uri(fig),
                                 f"Time traces of {base.name}{colours}. Dashed: the pressure on the line side of "
                                 "a filter (its tap). Pressures in psi (MPa on the right), flows in gpm (L/min on "
                                 "the right). Bottom right: the tracking error the seed tabulates, one point per "
                                 "cycle of the sine.",
                                 f"Time traces of {base.name}{other}", tall=True))
    return sec
