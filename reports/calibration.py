"""``build_calibration_report``: a lab fitted to measured data, and the effects traced in its residual.

What ``linhydro calibrate`` found, as the HTML and PDF of the crosstalk report (the same blocks,
stylesheet and printing: :mod:`reports.document`, :mod:`reports.html`, :mod:`reports.pdf`):

* the lab and the data, and for each measured signal the fit % and NRMSE of the lab file's model,
  of the fitted model, and after each effect the tracing loop accepted;
* the fitted parameters with their 95 % intervals, in SI and US units;
* each accepted effect: its name, where in the lab it sits, its fitted value and interval, the
  BIC it gained, and the loop's rounds (which candidates the residual pointed to, which were fitted);
* the evidence, per signal: measured against modelled, the residual's time trace, its amplitude
  spectrum with the significant peaks marked, and its autocorrelation with the 99 % band
  +-2.58/sqrt(N), before and after;
* what the residual still carries that no effect of the library explains.

The models compared are re-simulated here (:func:`model_states`) with
:func:`nonlinear.calibration.fit.simulate_like`: the lab file, the lab with the fitted parameters, and
the fitted lab with the accepted effects added one at a time, each at the value of the final
joint fit (the loop refits every effect it has accepted together each round; the last of these
models is the loop's own).  Each signal is compared on its own time base
(:meth:`nonlinear.calibration.data.Measurements.time_of`).
"""

from __future__ import annotations

import logging
import math
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure as MplFigure
from threadpoolctl import threadpool_limits

from linhydro.errors import LabError
from linhydro.lab import Lab
from linhydro.params import Param
from nonlinear.calibration.data import Measurements
from nonlinear.calibration.effects import BIC_ALIKE, BIC_MARGIN, LIBRARY, TraceResult
from nonlinear.calibration.findings import findings, fmt, signal_unit
from nonlinear.calibration.fit import FitResult, simulate_like
from nonlinear.calibration.paths import param_decl, with_params
from nonlinear.calibration.residuals import residual_report
from reports.build import BLAS_THREADS, FORMATS, _check_arguments, _write_text
from reports.document import Bullets, Figure, Paragraph, Section, Subheading, Table
from reports.formatting import DASH, GPM, PSI, figure_data_uri, num, si_and_us, si_us
from reports.html import render_html
from reports.pdf import check_available as check_pdf_available
from reports.pdf import write_pdf

__all__ = ["build_calibration_report", "model_states", "planned_files", "evidence_figure", "ModelState",
           "CALIBRATION_TITLES", "FILE_NAMES", "FORMATS"]

log = logging.getLogger(__name__)

#: Format -> file name (beside ``calibration.json``; distinct from the crosstalk report's names).
FILE_NAMES = {"html": "calibration.html", "pdf": "calibration.pdf"}

#: Section key -> heading, in the order of the report.
CALIBRATION_TITLES: dict[str, str] = {
    "summary": "At a glance",
    "errors": "Error per signal, step by step",
    "parameters": "Fitted parameters",
    "effects": "Effects found in the residual",
    "evidence": "The evidence: residuals before and after",
    "unexplained": "What remains unexplained",
}

# quantity -> (display kind of reports.formatting, plot scale: SI per plotted unit, plotted unit)
_QUANTITY = {"pressure": ("pressure", PSI, "psi"), "flow": ("flow", GPM, "gpm"), "position": ("length", 1e-3, "mm"),
             "command": ("length", 1e-3, "mm"), "error": ("length", 1e-3, "mm"), "velocity": ("", 1e-3, "mm/s")}
_MEASURED_STYLE = {"color": "black", "lw": 0.9}
_STYLES = ({"color": "0.55", "lw": 0.8, "ls": "--"}, {"color": "tab:orange", "lw": 0.8},
           {"color": "tab:blue", "lw": 0.8})     # lab file, fitted, with the effects


class _CalibrationSection(Section):
    """A section of the calibration report (its headings are :data:`CALIBRATION_TITLES`)."""

    @property
    def title(self) -> str:
        """The heading text (without its number)."""
        return CALIBRATION_TITLES[self.key]


@dataclass(frozen=True)
class ModelState:
    """One model the report compares with the data.

    Attributes
    ----------
    label : str
        ``"lab file"``, ``"fitted"``, or ``"+ <effect> (<component>)"`` for each accepted effect.
    lab : Lab
        The lab this model runs.
    model : dict of str to ndarray
        Its outputs for each measured, non-command signal, on that signal's time base.
    reports : dict of str to dict
        :func:`nonlinear.calibration.residuals.residual_report` of each of those signals.
    effect : dict or None
        The accepted effect this step adds (an entry of ``TraceResult.accepted``), or None.
    """

    label: str
    lab: Lab
    model: dict[str, np.ndarray]
    reports: dict[str, dict[str, Any]]
    effect: dict[str, Any] | None = None


# ---- the models compared ------------------------------------------------------------------------
def _fitted_names(meas: Measurements) -> list[str]:
    return [n for n in meas.signals if not n.endswith(".command")]


def _component(path: str) -> str:
    parts = path.split(".")
    return parts[1] if len(parts) == 3 else parts[0]


def _on_time_base(meas: Measurements, name: str, values: np.ndarray) -> np.ndarray:
    """A model output on the time base of signal ``name`` (interpolated from ``meas.t`` if it came on that)."""
    t = meas.time_of(name)
    values = np.asarray(values, dtype=float)
    if values.size == t.size:
        return values
    if values.size == meas.t.size:
        return np.interp(t, meas.t, values)
    raise LabError("--data", f"the model of {name!r} has {values.size} samples; the data have {t.size}.")


def _state(label: str, lab: Lab, meas: Measurements, effect: dict[str, Any] | None = None,
           sim: dict[str, np.ndarray] | None = None) -> ModelState:
    sim = simulate_like(lab, meas) if sim is None else sim
    names = _fitted_names(meas)
    model = {n: _on_time_base(meas, n, sim[n]) for n in names}
    reports = {}
    for n in names:
        t = meas.time_of(n)
        # the commands sampled at this signal's times (cross-correlation needs a common time base)
        inputs = {c: v for c, v in meas.signals.items()
                  if c.endswith(".command") and np.array_equal(meas.time_of(c), t)}
        reports[n] = residual_report(t, meas.signals[n], model[n], inputs)
    return ModelState(label, lab, model, reports, effect)


def model_states(lab: Lab, meas: Measurements, fit_result: FitResult,
                 trace_result: TraceResult | None = None) -> list[ModelState]:
    """The models a calibration compares with the data, each simulated once.

    Parameters
    ----------
    lab : Lab
        The lab as its file says (the fit's starting point).
    meas : Measurements
        The measured data.
    fit_result : FitResult
        :func:`nonlinear.calibration.fit.fit` of ``lab`` to ``meas``.
    trace_result : TraceResult or None
        :func:`nonlinear.calibration.effects.trace` started from the fitted lab, or None if it was not run.

    Returns
    -------
    list of ModelState
        The lab file's model, the fitted model (only if something was fitted), then one model per
        accepted effect, adding the
        effects in the order the loop accepted them, each at its value in the final joint fit
        (the last is the loop's final model).
    """
    from nonlinear.calibration.fit import offset_signal
    from nonlinear.calibration.paths import get_param

    fitted = with_params(lab, {p: v["value"] for p, v in fit_result.params.items()})
    # nothing fitted (--no-fit): the fit simulated the lab file's model already, and the fitted
    # model is the same one, not repeated
    states = [_state("lab file", lab, meas, sim=None if fit_result.params else fit_result.model)]
    if fit_result.params:
        states.append(_state("fitted", fitted, meas))
    so_far: dict[str, float] = {}
    accepted = trace_result.accepted if trace_result is not None else []
    for i, a in enumerate(accepted):
        before = with_params(fitted, so_far)
        so_far[a["path"]] = float(a["value"])
        # a sensor offset shifts its own signal only (linhydro.transducer.apply_transducer): the
        # step before it, shifted, with no simulation of its own (8 of them on a 10 s record with
        # five offsets cost the outside benchmark 2 minutes)
        sig = offset_signal(a["path"])
        sim = None
        if (i == len(accepted) - 1 and trace_result is not None and trace_result.model is not None
                and trace_result.lab is not None
                and all(get_param(trace_result.lab, p) == v for p, v in so_far.items())):
            # the loop's final model: its outputs are the trace's own (the same lab, the same run)
            sim = trace_result.model
        elif sig is not None and sig in states[-1].model:
            shift = float(a["value"]) - get_param(before, a["path"])
            sim = {**states[-1].model, sig: states[-1].model[sig] + shift}
        states.append(_state(f"+ {a['effect']} ({_component(a['path'])})", with_params(fitted, so_far), meas, a,
                             sim=sim))
    return states


# ---- words and numbers --------------------------------------------------------------------------
def _kind_of(name: str) -> tuple[str, float, str]:
    return _QUANTITY.get(name.rpartition(".")[2], ("", 1.0, "SI"))


def _signal_value(value: float, name: str) -> str:
    kind = _kind_of(name)[0]
    if kind:
        return si_and_us(value, kind)
    if name.endswith(".velocity"):
        return f"{num(value * 1e3)} mm/s ({num(value / 0.0254)} in/s)"
    return num(value)


def _param_value(value: float, decl: Param) -> str:
    if not math.isfinite(value):
        return DASH
    si, us = si_us(value, decl.kind, decl.unit)
    return si if us == DASH else f"{si} ({us})"


def _split_num(text: str) -> tuple[str, str]:
    n, _, unit = text.partition(" ")
    return n, unit


def _interval(ci: Sequence[float], decl: Param) -> str:
    lo, hi = float(ci[0]), float(ci[1])
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo <= 0:
        return "unbounded (not identifiable)"
    (lo_si, lo_us), (hi_si, hi_us) = si_us(lo, decl.kind, decl.unit), si_us(hi, decl.kind, decl.unit)
    (a, unit), (b, _) = _split_num(lo_si), _split_num(hi_si)
    out = f"{a} .. {b} {unit}".strip()
    if lo_us != DASH:
        (c, unit_us), (d, _) = _split_num(lo_us), _split_num(hi_us)
        out += f" ({c} .. {d} {unit_us})"
    return out


def _place(lab: Lab, path: str) -> str:
    """Where in ``lab`` the parameter at ``path`` sits, in words."""
    parts = path.split(".")
    section = parts[0]
    if section == "fluid":
        return "the oil, throughout the lab"
    if section == "hpu":
        return f"the HPU {lab.pump.name} (node {lab.pump.ports[0]})"
    comp = parts[1] if len(parts) == 3 else ""
    c = next((x for x in (*lab.components(), *lab.accumulators) if x.name == comp), None)
    ports = tuple(getattr(c, "ports", ()))
    if section == "accumulator" and c is not None:
        return f"accumulator {comp} at node {ports[0]} ({c.side} side)"
    if len(ports) == 2:
        return f"{section} {comp} between {ports[0]} and {ports[1]}"
    if ports:
        return f"{section} {comp} at node {ports[0]}"
    return f"{section} {comp}".strip()


def _white(rep: dict[str, Any]) -> str:
    return "white" if rep["whiteness"]["white"] else "NOT white"


def _peaks_text(rep: dict[str, Any]) -> str:
    pk = rep["peaks"]
    return ", ".join(f"{p['frequency_hz']:.3g} Hz ({p['over_median']:.0f}x median)" for p in pk) or "none"


def _xcorr_text(rep: dict[str, Any]) -> str:
    xc = rep.get("cross_correlation") or {}
    if not xc:
        return DASH
    return "; ".join(f"{c}: {v['max_abs_correlation']:.2f} at {v['lag_s'] * 1e3:+.0f} ms" for c, v in xc.items())


def _fitted_row(f: dict[str, Any]) -> str:
    """A round's fitted candidate: its screening fit (alone, the accepted effects held), and its
    joint fit with them where it was confirmed -- or why the joint fit did not bear it out."""
    decl = param_decl(f["path"])
    text = f"{f['effect']} at {f['path']}: alone {_param_value(f['value'], decl)}, BIC {f['bic']:.1f}"
    c = f.get("confirmed")
    if c:
        text += (f"; jointly {_param_value(c['value'], decl)} (95 % {_interval(c['ci95'], decl)}), "
                 f"BIC {c['bic']:.1f}")
    if f.get("not_confirmed"):
        text += " -- not confirmed: " + f["not_confirmed"]
    return text


def _rounds(trace_result: TraceResult) -> list[dict[str, Any]]:
    """Each round of the loop with its outcome: the candidate accepted (if any) and the BIC it gained."""
    out = []
    for i, r in enumerate(trace_result.rounds, start=1):
        fitted = list(r.get("fitted", []))
        # the loop names what it accepted (a candidate at its range's end is never it)
        best = next((f for f in fitted if f["path"] == r.get("accepted")), None)
        accepted = best is not None
        # the gain is the joint (confirming) fit's, against the base it was judged on
        joint = (best.get("confirmed") or best) if accepted else None
        # the BIC the round's fits were judged against: its base's on the round's frozen steps
        out.append({"round": i, "bic_before": r.get("bic_screen", r["bic_before"]), "ranked": r.get("ranked", []),
                    "fitted": fitted,
                    "accepted": joint,
                    "gain": (r.get("bic_screen", r["bic_before"]) - joint["bic"]) if joint else None,
                    "dropped": list(r.get("dropped", [])), "swapped": list(r.get("swapped", []))})
    return out


# ---- sections -----------------------------------------------------------------------------------
def _data_table(meas: Measurements) -> Table:
    rows = []
    for n, v in meas.signals.items():
        t = meas.time_of(n)
        rate = 1.0 / float(np.median(np.diff(t))) if t.size > 1 else math.nan
        rows.append((n, "input (command)" if n.endswith(".command") else "fitted", str(v.size), f"{num(rate)} Hz",
                     f"{t[0]:g} .. {t[-1]:g} s"))
    return Table(f"The data: {meas.source}", ("signal", "role", "samples", "sample rate", "time"), tuple(rows),
                 note="Each signal is compared with the model on its own time base.")


def _summary_section(lab: Lab, meas: Measurements, fit_result: FitResult, trace_result: TraceResult | None,
                     states: list[ModelState]) -> Section:
    sec = _CalibrationSection("summary")
    paths = ", ".join(fit_result.params) or "none"
    sims = fit_result.evaluations + (trace_result.simulations if trace_result is not None else 0)
    sec.blocks.append(Paragraph(
        f"The lab {lab.name} ({lab.source}) was fitted to the data {meas.source}: parameters {paths}; "
        f"{sims} simulations in all (the fit's {fit_result.evaluations}"
        + (f", the loop's {trace_result.simulations}" if trace_result is not None else "")
        + f"; the {len(states)} models compared below are simulated once more for this report)."))
    if trace_result is None:
        sec.blocks.append(Paragraph("The effect library was not searched (--no-trace)."))
    elif trace_result.accepted:
        sec.blocks.append(Paragraph(f"The residual was traced to {len(trace_result.accepted)} effect"
                                    f"{'s' if len(trace_result.accepted) != 1 else ''} the lab file lacks:"))
        sec.blocks.append(Bullets(tuple(f.sentence for f in findings(lab, fit_result.lab, trace_result.accepted,
                                                                       meas))))
    else:
        sec.blocks.append(Paragraph("No effect of the library earned its place (BIC): the fitted lab is the "
                                    "final model."))
    last = states[-1]
    shown = _shown(states)
    rows = []
    for n in last.reports:
        cells = [f"{st.reports[n]['fit_percent']:.2f}" for st, _ in shown]
        rows.append((n, *cells, _white(last.reports[n])))
    columns = [lbl for _, lbl in shown]
    sec.blocks.append(Table("Fit % of each signal", ("signal", *(f"fit %: {c}" for c in columns),
                                                     "final residual"), tuple(rows),
                            note="fit % = 100 (1 - ||y - yhat|| / ||y - mean(y)||); 100 % is a perfect model."))
    sec.blocks.append(_data_table(meas))
    if fit_result.warnings:
        sec.blocks.append(Paragraph("The fit warns:"))
        sec.blocks.append(Bullets(tuple(fit_result.warnings)))
    if trace_result is not None and trace_result.warnings:
        sec.blocks.append(Paragraph("The loop warns (candidates not accepted):"))
        sec.blocks.append(Bullets(tuple(trace_result.warnings)))
    return sec


def _errors_section(states: list[ModelState], meas: Measurements | None = None) -> Section:
    sec = _CalibrationSection("errors")
    fitted = any(st.label == "fitted" for st in states)
    sec.blocks.append(Paragraph(
        "For each measured signal, the error of each model in turn: the lab file as given, "
        + ("the lab with the fitted parameters, " if fitted else "")
        + "then with each effect the tracing loop accepted, added in the order it accepted "
        "them, each at its value in the final joint fit."))
    for n in states[-1].reports:
        rows = tuple((s.label, f"{s.reports[n]['fit_percent']:.2f}", f"{s.reports[n]['nrmse']:.4g}",
                      _in_data_unit(s.reports[n]["max_error"], n, meas), _white(s.reports[n]),
                      f"{s.reports[n]['whiteness']['ljung_box_p']:.2g}") for s in states)
        sec.blocks.append(Table(f"{n}: measured against each model",
                                ("model", "fit %", "NRMSE", "max |error|", "residual", "Ljung-Box p"), rows,
                                note="NRMSE = rms(e) / (max(y) - min(y)). White: Ljung-Box p > 0.01 and at most 5 % "
                                     "of the autocorrelation lags outside +-2.58/sqrt(N)."))
    return sec


def _parameters_section(fit_result: FitResult, trace_result: TraceResult | None) -> Section:
    sec = _CalibrationSection("parameters")
    effect_paths = {a["path"] for a in (trace_result.accepted if trace_result else [])}
    rows = []
    for p, v in fit_result.params.items():
        decl = param_decl(p)
        notes = []
        lo, hi = v["ci95"]
        if v.get("determined") is False:        # the fit's profile: flat to an end of its range
            notes.append("not determined by these data (the fit's warnings say why)")
        elif not (math.isfinite(lo) and math.isfinite(hi)) or lo <= 0 or hi / lo > 10:
            notes.append("not identifiable from these data")
        if v.get("at_bound"):
            notes.append("ended at the edge of its range")
        if p in effect_paths:
            notes.append("refitted as an effect (see the effects)")
        rows.append((p, decl.description, _param_value(v["initial"], decl), _param_value(v["value"], decl),
                     _interval(v["ci95"], decl), "; ".join(notes) or "well determined"))
    if not rows:
        sec.blocks.append(Paragraph("No parameter was fitted."))
        return sec
    sec.blocks.append(Table("Parameters fitted to the data", ("parameter", "meaning", "lab file", "fitted",
                                                             "95 % interval", "note"), tuple(rows),
                            note="Intervals from the Jacobian at the optimum (log scale). Not identifiable: the "
                                 "interval spans more than a factor 10."))
    return sec


def _findings_table(lab: Lab, meas: Measurements, fit_result: FitResult, trace_result: TraceResult) -> Table:
    """Each accepted effect in the data's units, beside the lab's and the calibrated value, with the ratio."""
    rows = []
    for f in findings(lab, fit_result.lab, trace_result.accepted, meas):
        unit = f" {f.unit}" if f.unit else ""
        same = math.isclose(f.lab_value, f.calibrated_value, rel_tol=1e-9)
        ratio = (f"{f.ratio:.3f} ({f.ratio_ci95[0]:.3f} .. {f.ratio_ci95[1]:.3f})"
                 if f.ratio is not None and f.ratio_ci95 is not None else DASH)
        readings = "; ".join(f"{r['effect']} at {r['path']}: {r['shown']} ({r['shown_ci95'][0]} .. "
                             f"{r['shown_ci95'][1]})" for r in f.readings) or DASH
        rows.append((f"{f.effect} {f.where}", f.shown(f.lab_value) + unit,
                     "same" if same else f.shown(f.calibrated_value) + unit, f.shown(f.value) + unit,
                     f"{f.shown(f.ci95[0])} .. {f.shown(f.ci95[1])}{unit}", ratio, readings))
    return Table("What was found, in the data's units", ("finding", "lab file", "calibrated", "found",
                                                          "95 % interval", "found / calibrated (95 %)",
                                                          "as well explained by"), tuple(rows),
                 note=f"The lab file's value is what the lab declared before any calibration (a calibrated lab's "
                      f"recorded seed); the calibrated value is where the loop started (after the fit step; the lab "
                      f"file's value when nothing was fitted). Intervals: HAC (Newey-West) sandwich, valid on a "
                      f"coloured residual. "
                      f"As well explained: candidates within {BIC_ALIKE:g} BIC points -- one finding, several "
                      f"readings.")


def _effects_section(lab: Lab, trace_result: TraceResult | None, meas: Measurements | None = None,
                     fit_result: FitResult | None = None) -> Section:
    sec = _CalibrationSection("effects")
    if trace_result is None:
        sec.blocks.append(Paragraph("The effect library was not searched (--no-trace)."))
        return sec
    sec.blocks.append(Paragraph(
        "Each round ranks every effect of the library at every place it can sit by how well the change it makes "
        "to the outputs lines up with the residual, fits the best few, and accepts the one that lowers the "
        f"Bayesian information criterion BIC = N ln(RSS/N) + k ln N the most, if by more than {BIC_MARGIN:g}. "
        "The loop stops when every residual is white or no candidate earns its place. Library: "
        + ", ".join(e.name for e in LIBRARY) + "."))
    rounds = _rounds(trace_result)
    gain = {r["accepted"]["path"]: (r["round"], r["gain"]) for r in rounds if r["accepted"]}
    if trace_result.accepted:
        rows = []
        for a in trace_result.accepted:
            decl = param_decl(a["path"])
            rnd, g = gain.get(a["path"], (None, None))
            rows.append((a["effect"], a.get("description", ""), _place(lab, a["path"]), a["path"],
                         _param_value(a["value"], decl), _interval(a["ci95"], decl),
                         f"{g:.1f} (round {rnd})" if g is not None else DASH))
        final_bic = trace_result.accepted[-1].get("bic")
        sec.blocks.append(Table("Effects accepted", ("effect", "what it is", "where in the lab", "parameter",
                                                     "value", "95 % interval", "BIC gain"), tuple(rows),
                                note="BIC gain: how much the effect lowered the BIC in the round it was accepted. "
                                     + (f"BIC of the final model: {final_bic:.1f}." if final_bic is not None
                                        else "")))
        if meas is not None and fit_result is not None:
            sec.blocks.append(_findings_table(lab, meas, fit_result, trace_result))
    else:
        sec.blocks.append(Paragraph("No effect was accepted."))
    if rounds:
        rows = []
        for r in rounds:
            ranked = ", ".join(f"{p} ({s:.2f})" for s, p in r["ranked"][:5]) or DASH
            fitted = "; ".join(_fitted_row(f) for f in r["fitted"]) or DASH
            if r["accepted"]:
                outcome = f"accepted {r['accepted']['effect']} at {r['accepted']['path']}"
            else:
                outcome = f"none lowers the BIC by more than {BIC_MARGIN:g}: the loop stops"
            if r["dropped"]:
                outcome += "; dropped " + ", ".join(r["dropped"]) + " (made redundant)"
            for old, new in r["swapped"]:
                outcome += f"; {new} in place of {old} (swapped)"
            rows.append((str(r["round"]), f"{r['bic_before']:.1f}", ranked, fitted, outcome))
        sec.blocks.append(Table("The rounds of the loop", ("round", "BIC before", "pointed to (signature match)",
                                                           "fitted", "outcome"), tuple(rows),
                                note="Signature match: |cos| of the angle between the scaled residual and the "
                                     "change the candidate makes to the scaled outputs (1: the same shape)."))
    if trace_result.unexplained is None:
        sec.blocks.append(Paragraph("The loop ended with every residual white."))
    elif rounds and rounds[-1]["accepted"] is None:
        sec.blocks.append(Paragraph("The loop ended because no candidate earned its place."))
    else:
        sec.blocks.append(Paragraph(f"The loop ended after its last round ({len(rounds)}) with residuals still "
                                    "not white."))
    return sec


def _spectrum(e: np.ndarray, rate: float) -> tuple[np.ndarray, np.ndarray]:
    """The residual's amplitude spectrum as :func:`nonlinear.calibration.residuals.spectrum_peaks` computes it."""
    spec = np.abs(np.fft.rfft((e - e.mean()) * np.hanning(e.size))) * 2 / e.size * 2
    return np.fft.rfftfreq(e.size, 1.0 / rate), spec


def _acf(e: np.ndarray, h: int) -> np.ndarray:
    """Autocorrelation at lags 0..h, as :func:`nonlinear.calibration.residuals.whiteness` computes it."""
    e = e - e.mean()
    f = np.fft.rfft(e, 2 * e.size)
    ac = np.fft.irfft(f * np.conj(f))[: h + 1]
    return ac / ac[0] if ac[0] > 0 else np.zeros(h + 1)


def _shown(states: list[ModelState]) -> list[tuple[ModelState, str]]:
    """The models the figures show: the lab file, the fitted lab (if fitted), and the final model with its effects."""
    out = [(st, st.label) for st in states if st.effect is None]
    k = sum(st.effect is not None for st in states)
    if k:
        out.append((states[-1], f"with the effect{'s' if k > 1 else ''}"))
    return out


def _secondary(ax: Axes, kind: str) -> None:
    """MPa beside psi, L/min beside gpm, on the right axis."""
    if kind == "pressure":
        sec = ax.secondary_yaxis("right", functions=(lambda p: p * PSI / 1e6, lambda m: m * 1e6 / PSI))
        sec.set_ylabel("MPa")
    elif kind == "flow":
        sec = ax.secondary_yaxis("right", functions=(lambda q: q * GPM * 6e4, lambda lpm: lpm / (GPM * 6e4)))
        sec.set_ylabel("L/min")
    else:
        return
    sec.tick_params(labelsize=7)


def evidence_figure(name: str, meas: Measurements, states: list[ModelState]) -> MplFigure:
    """The residual of signal ``name`` before and after: trace, residual, spectrum, autocorrelation.

    Parameters
    ----------
    name : str
        A measured, non-command signal.
    meas : Measurements
        The data.
    states : list of ModelState
        From :func:`model_states`; the lab file's model, the fitted one and the final one are shown.

    Returns
    -------
    matplotlib.figure.Figure
        Four panels: measured against modelled; the residual e = measured - model; its amplitude
        spectrum with the significant peaks marked (and the 5x-median threshold dotted); its
        autocorrelation with the 99 % band +-2.58/sqrt(N) shaded.
    """
    t, y = meas.time_of(name), meas.signals[name]
    rate = 1.0 / float(np.median(np.diff(t)))
    kind, scale, unit = _kind_of(name)
    if name in meas.units:          # plotted in the unit the data were recorded in
        unit, scale = signal_unit(name, meas)
        kind = ""                   # (no second axis: the data's unit is the one to read)
    fig = MplFigure(figsize=(10, 6.6))
    (ax_m, ax_e), (ax_s, ax_r) = fig.subplots(2, 2)
    ax_m.plot(t, y / scale, label="measured", **_MEASURED_STYLE)
    band = 0.0
    labelled: list[float] = []
    for k, ((st, label), style) in enumerate(zip(_shown(states), _STYLES, strict=False)):
        e = y - st.model[name]
        rep = st.reports[name]
        ax_m.plot(t, st.model[name] / scale, label=label, **style)
        ax_e.plot(t, e / scale, label=label, **style)
        f, amp = _spectrum(e, rate)
        ax_s.loglog(f[1:], np.maximum(amp[1:], 1e-300) / scale, label=label, **style)
        ax_s.axhline(5 * float(np.median(amp[1:])) / scale, color=style["color"], ls=":", lw=0.7)
        for pk in rep["peaks"]:
            fp = pk["frequency_hz"]
            i = int(np.argmin(np.abs(f - fp)))
            ax_s.plot(f[i], amp[i] / scale, marker="v", ms=6, color=style["color"], ls="none")
            if all(abs(fp - g) > 0.05 * g for g in labelled):     # one label per frequency
                labelled.append(fp)
                ax_s.annotate(f"{fp:.3g} Hz", (f[i], amp[i] / scale), textcoords="offset points",
                              xytext=(4, 2 + 8 * k), fontsize=6, color=style["color"])
        w = rep["whiteness"]
        h = int(w["lags"])
        band = float(w["band"])
        ax_r.plot(np.arange(1, h + 1) / rate * 1e3, _acf(e, h)[1:], marker=".", ms=3, label=label, **style)
    ax_r.axhspan(-band, band, color="tab:green", alpha=0.15, label="99 % band")
    ax_r.axhline(0.0, color="0.3", lw=0.5)
    ax_m.set_title(f"{name}: measured and modelled", fontsize=9)
    ax_e.set_title("residual e = measured - model", fontsize=9)
    ax_s.set_title("amplitude spectrum of e (triangles: significant peaks; dotted: 5x median)", fontsize=9)
    ax_r.set_title(f"autocorrelation of e (shaded: +-2.58/sqrt(N) = +-{band:.3f})", fontsize=9)
    for ax in (ax_m, ax_e):
        ax.set_ylabel(unit)
        ax.set_xlabel("time [s]")
        _secondary(ax, kind)
    ax_s.set_ylabel(f"amplitude [{unit}]")
    ax_s.set_xlabel("frequency [Hz]")
    ax_r.set_xlabel("lag [ms]")
    ax_r.set_ylabel("r(lag)")
    ax_m.legend(fontsize=6, loc="best")
    ax_r.legend(fontsize=6, loc="upper right")
    for ax in fig.axes:
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=7)
    fig.tight_layout()
    return fig


def _finding_windows(meas: Measurements, states: list[ModelState]) -> list[Any]:
    """For each accepted physical effect, its evidence on the signal and the window where its
    signature (the model with it less the model before it) lives (:mod:`reports.finding_window`).
    A sensor offset shifts its signal everywhere: it has no window of its own."""
    from nonlinear.calibration.fit import noise_level, offset_signal
    from reports.finding_window import SHARE, finding_figure, signature_windows, strongest_signal

    blocks: list[Any] = []
    for prev, st in zip(states, states[1:], strict=False):
        if st.effect is None or offset_signal(st.effect["path"]) is not None:
            continue
        sig = {n: st.model[n] - prev.model[n] for n in st.model}
        name = strongest_signal(sig, {n: noise_level(meas.signals[n]) for n in sig})
        t = meas.time_of(name)
        windows = signature_windows(t, sig[name])
        if name in meas.units:
            unit, scale = signal_unit(name, meas)
        else:
            _, scale, unit = _kind_of(name)
        what = f"{st.effect['effect']} at {_component(st.effect['path'])}"
        fig = finding_figure(t, meas.signals[name], prev.model[name], st.model[name], windows, name, unit, scale,
                             what)
        spans = " and ".join(f"{a:.3g}-{b:.3g} s" for a, b in windows)
        blocks.append(Subheading(f"Where {what} shows"))
        blocks.append(Figure(figure_data_uri(fig),
                             f"{name} over {spans}, where the change {what} makes to the "
                             f"model is at least {100 * SHARE:.0f} % of its largest: measured (black), the model "
                             "before it (orange) and with it (blue), and both residuals.",
                             f"Evidence for {what}"))
    return blocks


def _evidence_section(meas: Measurements, states: list[ModelState]) -> Section:
    sec = _CalibrationSection("evidence")
    sec.blocks.append(Paragraph(
        "What pointed to the effects: a model that lacks one leaves a residual with structure -- a peak in its "
        "spectrum, correlation from one sample to the next, correlation with a command. A complete model "
        "leaves only the sensors' noise: a flat spectrum and an autocorrelation inside the band."))
    sec.blocks += _finding_windows(meas, states)
    shown = _shown(states)
    for n in states[-1].reports:
        sec.blocks.append(Subheading(n))
        fig = evidence_figure(n, meas, states)
        labels = ", ".join(lbl for _, lbl in shown)
        sec.blocks.append(Figure(figure_data_uri(fig),
                                 f"{n}: measured (black) against the models ({labels}); the residual; its amplitude "
                                 "spectrum with the significant peaks marked; its autocorrelation with the 99 % "
                                 "whiteness band.", f"Residual evidence for {n}", tall=True))
        rows = tuple((lbl, f"{st.reports[n]['whiteness']['ljung_box_p']:.2g}",
                      f"{100 * st.reports[n]['whiteness']['fraction_outside_band']:.0f} %", _peaks_text(st.reports[n]),
                      _xcorr_text(st.reports[n])) for st, lbl in shown)
        sec.blocks.append(Table(f"{n}: the residual's signature", ("model", "Ljung-Box p", "lags outside band",
                                                                  "spectral peaks", "largest correlation with a "
                                                                                    "command"), rows,
                                note="Peaks: amplitude above 5x the spectrum's median. Correlation with a command: "
                                     "the largest |normalised cross-correlation| and its lag."))
    return sec


def _in_data_unit(value: float, name: str, meas: Measurements | None) -> str:
    """A value of signal ``name`` [SI] in the unit the data recorded it in (else SI and US units)."""
    if meas is None or name not in meas.units:
        return _signal_value(value, name)
    unit, scale = signal_unit(name, meas)
    return f"{fmt(value / scale)} {unit}"


def _unexplained_section(states: list[ModelState], traced: bool, meas: Measurements | None = None) -> Section:
    sec = _CalibrationSection("unexplained")
    last = states[-1]
    left = {n: r for n, r in last.reports.items() if not r["whiteness"]["white"]}
    biased = {n: r["mean_test"] for n, r in last.reports.items() if r.get("mean_test", {}).get("biased")}
    model = "the final model" if traced else "the fitted model (the effect library was not searched)"
    if biased:
        sec.blocks.append(Paragraph(f"The residual of {model} is biased in {len(biased)} signal"
                                    f"{'s' if len(biased) != 1 else ''} (its mean differs from zero by a t-test with "
                                    "the HAC variance of the mean, 1 % level): a constant offset the model does not "
                                    "carry -- a sensor's zero error, or a leakage or load the lab file lacks."))
        sec.blocks.append(Bullets(tuple(f"{n}: mean misfit {_in_data_unit(m['mean'], n, meas)} (95 %: +-"
                                        f"{_in_data_unit(1.96 * m['se'], n, meas)}), t = {m['t']:.1f}."
                                        for n, m in biased.items())))
    if not left:
        sec.blocks.append(Paragraph(f"Every residual of {model} is white -- what is left looks like the sensors' "
                                    "noise" + (", besides the bias above." if biased else ".")))
        return sec
    sec.blocks.append(Paragraph(f"The residual of {model} is still not white in {len(left)} signal"
                                f"{'s' if len(left) != 1 else ''}: something the model lacks"
                                + (", and no effect of the library explains it" if traced else "") + "."))
    sec.blocks.append(Bullets(tuple(
        f"{n}: Ljung-Box p = {r['whiteness']['ljung_box_p']:.2g}, "
        f"{100 * r['whiteness']['fraction_outside_band']:.0f} % of the lags outside the band; spectral peaks: "
        f"{_peaks_text(r)}; correlation with a command: {_xcorr_text(r)}; fit {r['fit_percent']:.2f} %."
        for n, r in left.items())))
    sec.blocks.append(Paragraph(
        "A peak at a fixed frequency that no command carries (pump flow ripple), friction that depends on the "
        "direction of motion, or a sensor's own lag need equations the library does not have yet."))
    return sec


# ---- the files ----------------------------------------------------------------------------------
def planned_files(out_dir: Path, formats: Sequence[str] = FORMATS) -> dict[str, Path]:
    """The files :func:`build_calibration_report` would write.

    Parameters
    ----------
    out_dir : Path
        The report folder.
    formats : sequence of {"html", "pdf"}
        The formats asked for.

    Returns
    -------
    dict of str to Path
        Format -> file (``calibration.html``, ``calibration.pdf``).

    Raises
    ------
    LabError
        An unknown or empty list of formats.
    """
    fmts = tuple(dict.fromkeys(str(f).strip().lower() for f in formats))
    if not fmts or "" in fmts:
        raise LabError("--report", "is empty; ask for \"html\", \"pdf\" or both.")
    bad = [f for f in fmts if f not in FORMATS]
    if bad:
        raise LabError("--report", f"{', '.join(bad)} is not a report format; the formats are html and pdf.")
    return {f: Path(out_dir) / FILE_NAMES[f] for f in fmts}


def build_calibration_report(lab: Lab, meas: Measurements, fit_result: FitResult,
                             trace_result: TraceResult | None, out_dir: Path, formats: Sequence[str] = FORMATS,
                             overwrite: bool = False, *, states: list[ModelState] | None = None) -> dict[str, Path]:
    """Write the report of a calibration: the error before and after, the effects found, the evidence.

    Parameters
    ----------
    lab : Lab
        The lab as its file says (the fit's starting point).
    meas : Measurements
        The measured data (:func:`nonlinear.calibration.data.read_measurements`).
    fit_result : FitResult
        :func:`nonlinear.calibration.fit.fit` of ``lab`` to ``meas``.
    trace_result : TraceResult or None
        :func:`nonlinear.calibration.effects.trace` started from the fitted lab; None if it was not run.
    out_dir : Path
        Folder for ``calibration.html`` and ``calibration.pdf``; created if missing.
    formats : sequence of {"html", "pdf"}
        Which files to write.  The PDF is printed from the same HTML.
    overwrite : bool
        Replace report files already in ``out_dir``; without it an existing file is refused
        before any work is done.
    states : list of ModelState, optional
        :func:`model_states` of these arguments, if already computed (saves the simulations).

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
    fmts = _check_arguments(lab, [], formats)
    if not isinstance(fit_result, FitResult):
        raise LabError("fit_result", f"expected a FitResult (nonlinear.calibration.fit.fit), got "
                       f"{type(fit_result).__name__}.")
    if trace_result is not None and not isinstance(trace_result, TraceResult):
        raise LabError("trace_result", f"expected a TraceResult (nonlinear.calibration.effects.trace) or None, got "
                       f"{type(trace_result).__name__}.")
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise LabError(str(out_dir), "exists and is not a directory; give a directory for the report.")
    targets = planned_files(out_dir, fmts)
    existing = [str(p) for p in targets.values() if p.exists()]
    if existing and not overwrite:
        raise LabError(str(out_dir), f"already holds {', '.join(existing)}; refusing to overwrite it "
                       "(pass overwrite=True, or --overwrite on the command line, to replace it).")
    if "pdf" in fmts:
        check_pdf_available()
    out_dir.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    with threadpool_limits(limits=BLAS_THREADS, user_api="blas"):
        states = states or model_states(lab, meas, fit_result, trace_result)
    timings = {"simulations": time.perf_counter() - t0}
    t0 = time.perf_counter()
    sections = [_summary_section(lab, meas, fit_result, trace_result, states), _errors_section(states, meas),
                _parameters_section(fit_result, trace_result), _effects_section(lab, trace_result, meas, fit_result),
                _evidence_section(meas, states), _unexplained_section(states, trace_result is not None, meas)]
    effects = [a["effect"] for a in (trace_result.accepted if trace_result else [])]
    subtitle = (f"Data: {meas.source}. Fitted: {', '.join(fit_result.params) or 'nothing'}. Effects found: "
                + (", ".join(effects) if effects else "none" if trace_result is not None else "not searched") + ".")
    html = render_html(f"{lab.name}: calibration against measured data", subtitle, sections,
                       template="calibration.html.j2")
    timings["sections and html"] = time.perf_counter() - t0
    written: dict[str, Path] = {}
    if "html" in targets:
        _write_text(targets["html"], html)
        written["html"] = targets["html"]
    if "pdf" in targets:
        t0 = time.perf_counter()
        tmp = targets["pdf"].with_name(targets["pdf"].name + ".part")
        try:
            write_pdf(html, tmp)
            os.replace(tmp, targets["pdf"])
        finally:
            tmp.unlink(missing_ok=True)
        timings["pdf"] = time.perf_counter() - t0
        written["pdf"] = targets["pdf"]
    log.info("calibration report timings [s]: %s", {k: round(v, 2) for k, v in timings.items()})
    return written
