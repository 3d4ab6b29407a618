"""One calibration as ``linhydro calibrate`` runs it: fit, trace, findings, the fitted lab file.

The command line parses its options and prints; everything it does between lives here, so a
notebook gets the same run (issue 13 item 5):

* :func:`fit_specs` -- the parameters to fit, from ``--fit`` or the lab's ``[[uncertain]]``;
* :func:`run_calibration` -- the fit, the trace of the residual to the effect library, the
  findings and every model state compared with the data, as a :class:`CalibrationRun`;
* :func:`fitted_lab_document` -- the lab file with what was fitted and found recorded as choices;
* :func:`write_calibration` -- ``fitted_lab.toml``, ``calibration.json`` and the report files;
* :func:`calibration_text` -- the summary the command prints.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from linhydro.errors import LabError
from linhydro.lab import Lab
from nonlinear.calibration.data import Measurements
from nonlinear.calibration.fit import FitResult, fit, parse_fit_spec

__all__ = ["CalibrationRun", "calibration_text", "fit_specs", "fitted_lab_document", "output_files",
           "run_calibration", "run_records", "write_calibration"]


@dataclass
class CalibrationRun:
    """Everything one calibration produced.

    Attributes
    ----------
    lab : Lab
        The lab as its file says (the fit's starting point).
    data : str
        Where the measurements came from (as the user named it).
    fit : FitResult
        The fit of the named parameters (none fitted under ``--no-fit``).
    trace : TraceResult or None
        The trace of the residual to the effect library (None without ``--trace``).
    states : list of ModelState or None
        The lab file's model, the fitted one, then each accepted effect added in turn.
    report : dict
        The run as JSON-ready data (``calibration.json``; ``--json`` prints it).
    final_lab : Lab
        The fitted lab with every accepted effect in it.
    """

    lab: Lab
    data: str
    fit: FitResult
    trace: Any
    states: list[Any] | None
    report: dict[str, Any]
    final_lab: Lab


def fit_specs(lab: Lab, fits: Sequence[str], no_fit: bool) -> list[tuple[str, float, float]]:
    """The parameters to fit: ``fits`` (``path`` or ``path=lo..hi``), else the lab's ``[[uncertain]]``.

    Raises
    ------
    LabError
        ``--no-fit`` with ``--fit``, or nothing to fit and no ``--no-fit``.
    """
    if no_fit and fits:
        raise LabError("--no-fit", "--no-fit and --fit contradict each other; give one.")
    if not fits and not no_fit:
        unc = lab.raw.get("uncertain", [])
        fits = tuple(f"{u['parameter']}={u['range']}" if "range" in u else u["parameter"] for u in unc
                     if isinstance(u, dict) and "parameter" in u)
    if not fits and not no_fit:
        raise LabError("--fit", "name the parameters to fit with --fit, mark them [[uncertain]] in the lab file, "
                                "or pass --no-fit.")
    return [parse_fit_spec(f, lab) for f in fits]


def run_calibration(lab: Lab, meas: Measurements, specs: list[tuple[str, float, float]], data: str,
                    weighting: str = "spread", sensors: bool = False, trace: bool = True,
                    progress: bool = False) -> CalibrationRun:
    """Fit ``specs`` to ``meas``, then trace what the residual still carries to the effect library.

    Parameters
    ----------
    lab : Lab
        The lab as its file says.
    meas : Measurements
        The measured data (:func:`nonlinear.calibration.data.read_measurements`).
    specs : list of (path, lower, upper)
        The parameters to fit (:func:`fit_specs`); empty to take the lab's model as it stands.
    data : str
        Where the data came from, for the report and the fitted lab's choices.
    weighting : {"spread", "noise"}
        Each signal's residual scaled by its spread or by its measurement noise.
    sensors : bool
        Let the trace also consider each measured signal's transducer lag and delay.
    trace : bool
        Trace the residual after the fit.
    progress : bool
        Progress bars on stderr for the trace's rounds.
    """
    res = fit(lab, meas, specs, weighting=weighting)
    rep: dict[str, Any] = {"lab": lab.name, "data": data, "params": res.params, "evaluations": res.evaluations,
                           "simulations": res.evaluations, "warnings": list(res.warnings),
                           "signals": {n: {"before": res.before[n], "after": res.after[n]} for n in res.before}}
    if not trace:
        return CalibrationRun(lab, data, res, None, None, rep, res.lab)
    from nonlinear.calibration.effects import LIBRARY, SENSOR_EFFECTS
    from nonlinear.calibration.effects import trace as trace_residual
    from nonlinear.calibration.findings import findings
    from reports.calibration import model_states

    tr = trace_residual(res.lab, meas, library=LIBRARY + (SENSOR_EFFECTS if sensors else ()), weighting=weighting,
                        progress=progress, lab_model=res.model)
    states = model_states(lab, meas, res, tr)
    found = findings(lab, res.lab, tr.accepted, meas)
    rep["effects"] = {"accepted": tr.accepted, "findings": [f.as_dict() for f in found], "rounds": tr.rounds,
                      "unexplained": tr.unexplained, "without_released_air": tr.reduced}
    rep["simulations"] = res.evaluations + tr.simulations
    rep["warnings"] += tr.warnings
    for n in rep["signals"]:
        rep["signals"][n]["after_effects"] = states[-1].reports[n]
        rep["signals"][n]["after_each_effect"] = [
            {"effect": s.effect["effect"], "path": s.effect["path"], **s.reports[n]}
            for s in states if s.effect is not None]
    return CalibrationRun(lab, data, res, tr, states, rep, tr.lab)


def run_records(lab: Lab, records: Sequence[Any], specs: list[tuple[str, float, float]],
                weighting: str = "noise") -> CalibrationRun:
    """Fit ``specs`` to several records at once, each at its condition (:mod:`nonlinear.calibration.records`).

    No trace: the effect loop follows one record's residual; run it on each record from the fitted
    lab (``calibrate --no-fit``).  ``report["records"]`` lists each record and its condition;
    ``report["signals"]`` is keyed by :func:`~nonlinear.calibration.records.record_key`.
    """
    from nonlinear.calibration.records import fit_records

    res = fit_records(lab, records, specs, weighting=weighting)
    data = " + ".join(r.source for r in records)
    rep: dict[str, Any] = {"lab": lab.name, "data": data, "params": res.params, "evaluations": res.evaluations,
                           "simulations": res.evaluations, "warnings": list(res.warnings),
                           "records": [{"data": r.source, "condition": dict(r.condition)} for r in records],
                           "signals": {n: {"before": res.before[n], "after": res.after[n]} for n in res.before}}
    return CalibrationRun(lab, data, res, None, None, rep, res.lab)


def fitted_lab_document(run: CalibrationRun) -> dict[str, Any]:
    """The lab file's tables with the run written in: the final lab's values, what was fitted no
    longer ``[[uncertain]]``, and each fitted parameter and accepted effect recorded as a
    ``[[choice]]`` with its interval and where it came from."""
    doc = dict(run.final_lab.raw)
    left = [u for u in doc.get("uncertain", []) if u.get("parameter") not in run.fit.params]
    doc.pop("uncertain", None)
    if left:
        doc["uncertain"] = left
    doc["choice"] = list(doc.get("choice", []))
    for a in (run.report.get("effects") or {}).get("accepted", []):
        doc["choice"].append({"parameter": f"{a['path']} (effect found: {a['effect']})", "seed": "not declared",
                              "chosen": f"{a['value']:.6g}", "reason": f"traced from the residual of {run.data} "
                              f"(BIC {a['bic']:.1f}); 95 % interval {a['ci95'][0]:.4g} .. {a['ci95'][1]:.4g}"})
    for p, v in run.fit.params.items():
        doc["choice"].append({"parameter": f"{p} (fitted)", "seed": f"{v['initial']:g} {v['unit']}",
                              "chosen": f"{v['value']:.6g} {v['unit']}",
                              "reason": f"fitted to {run.data}; " + (v.get("not_determined") or
                                        f"95 % interval {v['ci95'][0]:.4g} .. {v['ci95'][1]:.4g}")})
    return doc


def output_files(out_dir: Path, report_files: dict[str, Path]) -> list[Path]:
    """Every file :func:`write_calibration` writes into ``out_dir`` (to refuse an overwrite first)."""
    return [out_dir / "fitted_lab.toml", out_dir / "calibration.json", *report_files.values()]


def write_calibration(run: CalibrationRun, meas: Measurements, out_dir: Path,
                      report_formats: Sequence[str] = (), overwrite: bool = False) -> list[Path]:
    """Write ``fitted_lab.toml``, ``calibration.json`` and the report's ``report_formats`` into ``out_dir``.

    The caller refuses to overwrite (:func:`output_files` names what is written); ``overwrite``
    is passed on to the report's own check.
    """
    import tomli_w

    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "fitted_lab.toml").write_text("# Written by `linhydro calibrate`.\n"
                                             + tomli_w.dumps(fitted_lab_document(run)))
    (out_dir / "calibration.json").write_text(json.dumps(run.report, indent=2))
    written = [out_dir / "fitted_lab.toml", out_dir / "calibration.json"]
    if report_formats:
        from reports.calibration import build_calibration_report

        files = build_calibration_report(run.lab, meas, run.fit, run.trace, out_dir, formats=tuple(report_formats),
                                         overwrite=overwrite, states=run.states)
        written += list(files.values())
    return written


def calibration_text(run: CalibrationRun, meas: Measurements) -> str:
    """The summary ``linhydro calibrate`` prints: fitted values, each signal's fit, the effects
    found and what is left unexplained."""
    rep, res = run.report, run.fit
    out = [f"linhydro calibrate: {run.lab.name} against {run.data} ({rep['simulations']} simulations)"]
    for i, r in enumerate(rep.get("records", [])):
        cond = ", ".join(f"{p} = {_quantity(p, v)}" for p, v in r["condition"].items()) or "the lab file as it is"
        out.append(f"  [{i + 1}] {r['data']}: {cond}")
    out += [f"  ! {w}" for w in rep["warnings"]]
    for p, v in res.params.items():
        ci = ("not determined by these data: see above" if v.get("determined") is False      # (fit's profile)
              else f"95 % {v['ci95'][0]:.3g} .. {v['ci95'][1]:.3g}")
        out.append(f"  {p}: {v['initial']:.4g} -> {v['value']:.4g} {v['unit']} ({ci})")
    for n, r in rep["signals"].items():
        b, a = r["before"], r["after"]
        white = "white" if a["whiteness"]["white"] else "NOT white"
        if res.params:
            out.append(f"  {n:<16} fit {b['fit_percent']:6.2f} % -> {a['fit_percent']:6.2f} %, NRMSE "
                       f"{b['nrmse']:.4f} -> {a['nrmse']:.4f}, residual {white}")
        else:       # nothing fitted: the lab file's model is the fitted one; said once
            out.append(f"  {n:<16} fit {b['fit_percent']:6.2f} %, NRMSE {b['nrmse']:.4f}, residual {white}")
    eff = rep.get("effects")
    if eff is not None:
        from nonlinear.calibration.findings import fmt, signal_unit

        if eff["accepted"]:
            for a, f in zip(eff["accepted"], eff["findings"], strict=True):
                out.append(f"  effect found: {a['effect']} at {a['path']}: {f['sentence']}")
            for n, r in rep["signals"].items():
                b, a = r["before"], r["after_effects"]
                out.append(f"  {n:<16} fit {b['fit_percent']:6.2f} % before, "
                           f"{a['fit_percent']:6.2f} % with the effects")
        else:
            out.append("  no effect from the library earns its place (BIC).")
        for n, u in (eff["unexplained"] or {}).items():
            pk = ", ".join(f"{p['frequency_hz']:.3g} Hz" for p in u["peaks"]) or "no spectral peak"
            p_lb = u["whiteness"]["ljung_box_p"]
            white = "white" if u["whiteness"]["white"] else f"not white (Ljung-Box p = {p_lb:.2g})"
            m = u["mean"]
            su, sc = signal_unit(n, meas)
            bias = (f"; its mean is off by {fmt(m['mean'] / sc)} {su} (95 %: +-{fmt(1.96 * m['se'] / sc)}, "
                    f"HAC): a bias no accepted effect explains" if m["biased"] else "")
            out.append(f"  unexplained in {n}: residual {white}{bias}; peaks: {pk}")
    return "\n".join(out)


def _quantity(path: str, value: float) -> str:
    """``value`` [SI] of ``path`` in units an engineer reads (bar and psi for a pressure)."""
    from nonlinear.calibration.paths import param_decl

    unit = param_decl(path).unit
    if unit == "Pa":
        return f"{value / 1e5:.4g} bar ({value / 6894.757:.4g} psi)"
    return f"{value:.4g} {unit}".strip()
