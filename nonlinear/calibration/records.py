"""One fit over several records, each taken at a known condition of the lab (``calibrate --data A --data B``).

A condition-monitoring rig is recorded in states its operators know: the ZeMA rig's cycles carry
their accumulators' labelled precharge (130 bar, 115 bar).  One record cannot tell some parameters
apart -- above its precharge an accumulator's gas fixes only ``V_T P_0^(1/n)``, so a gas volume
that follows the label and one that does not are the same to a single cycle -- but two records at
different labels can: the share that follows the label changes between them, the rest does not.

:func:`fit_records` fits the shared parameters to every record at once.  Each record is simulated
with its own condition (``{path: value}``, the label's value; :func:`parse_conditions` reads them
from ``--condition "path=v1, v2"``, one value per record in order) over the lab as its file says,
and the residuals are stacked with the weights :func:`nonlinear.calibration.fit.fit` gives one
record.  The fit is the same least squares (log10 for positive parameters, SciPy's trust-region
reflective search, forward differences of :data:`nonlinear.calibration.fit.DIFF_STEP`), and the
intervals are the same HAC sandwich (:mod:`nonlinear.calibration.covariance`), the records
entering as independent score series.  The fitted lab keeps the lab file's own value of every
condition: the conditions belong to the records, not to the rig.

Sensor offsets are not fitted across records (each record's transducers have their own); the
effect loop runs on one record (``calibrate --no-fit`` on each, from the fitted lab).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from linhydro.errors import LabError
from linhydro.lab import Lab
from nonlinear.calibration.covariance import sandwich_covariance
from nonlinear.calibration.data import Measurements
from nonlinear.calibration.fit import (
    DIFF_STEP,
    TIGHT_ATOL_SCALE,
    TIGHT_RTOL,
    FitResult,
    _commands,
    _fitted_signals,
    bound_reached,
    offset_signal,
    residual_weights,
    simulate_like,
    time_groups,
)
from nonlinear.calibration.paths import get_param, param_decl, with_params
from nonlinear.calibration.residuals import residual_report

__all__ = ["Record", "fit_records", "parse_conditions", "record_key"]


@dataclass
class Record:
    """One record and the condition the lab was in when it was taken.

    Attributes
    ----------
    meas : Measurements
        The measured signals (:func:`nonlinear.calibration.data.read_measurements`).
    source : str
        Where they came from, as the user named it.
    condition : dict of str to float
        Parameter path to its value [SI] for this record (``accumulator.acc.precharge``: 115e5).
    """

    meas: Measurements
    source: str
    condition: dict[str, float] = field(default_factory=dict)


def record_key(signal: str, index: int) -> str:
    """The name of record ``index``'s (0-based) ``signal`` in a several-record fit's reports."""
    return f"{signal} [{index + 1}]"


def parse_conditions(specs: Sequence[str], n_records: int) -> list[dict[str, float]]:
    """``--condition "path=v1, v2, ..."`` (one value per record, in the order of ``--data``) -> per-record dicts.

    Values are quantities with units (``"115 bar"``) or bare numbers in the parameter's SI unit.

    Raises
    ------
    LabError
        A spec without ``=``, an unknown parameter, a value of the wrong kind, or a count of values
        other than ``n_records``.
    """
    from linhydro.units import to_si

    out: list[dict[str, float]] = [{} for _ in range(n_records)]
    for spec in specs:
        path, eq, values = spec.partition("=")
        path = path.strip()
        if not eq or not path or not values.strip():
            raise LabError("--condition", f"{spec!r}: write path=value, one value per --data in order, e.g. "
                           f"\"accumulator.acc.precharge=130 bar, 115 bar\".")
        if offset_signal(path) is not None:
            raise LabError("--condition", f"{spec!r}: a sensor offset is not a condition of the lab; fit it "
                                          f"on each record (calibrate --no-fit).")
        decl = param_decl(path)
        items = [v.strip() for v in values.split(",")]
        if len(items) != n_records:
            raise LabError("--condition", f"{path} is given {len(items)} value(s) for {n_records} record(s) "
                                          f"(--data); give one per record, in the order of --data.")
        for i, text in enumerate(items):
            try:
                out[i][path] = float(text)          # a bare number: SI, as for --fit
            except ValueError:
                out[i][path] = to_si(text, decl.unit, f"--condition {path}")
            if not math.isfinite(out[i][path]):
                raise LabError("--condition", f"{path}: {text!r} is not a finite value.")
    return out


def _check(lab: Lab, records: Sequence[Record], specs: Sequence[tuple[str, float, float]]) -> None:
    if not records:
        raise LabError("--data", "no record to fit.")
    if not specs:
        raise LabError("--fit", "a fit over several records needs parameters to fit (--fit or [[uncertain]]); "
                                "to trace one record as the lab stands, give one --data and --no-fit.")
    fitted = {p for p, _, _ in specs}
    for p, _, _ in specs:
        if offset_signal(p) is not None:
            raise LabError("--fit", f"{p}: a sensor offset belongs to one record's transducer; fit it on each "
                                    f"record (calibrate --no-fit), not across several.")
    for r in records:
        both = fitted & set(r.condition)
        if both:
            raise LabError("--condition", f"{sorted(both)[0]} is both fitted and given per record; give one.")
        if not _fitted_signals(r.meas):
            raise LabError("--data", f"{r.source}: the data hold only commands; nothing to fit to.")
        for p in r.condition:
            try:
                get_param(lab, p)
            except LabError as exc:
                raise LabError("--condition", exc.message) from None


#: the cost's rise along the weakest direction, as a share of what the local curvature predicts,
#: below which that direction is taken as flat (a quadratic cost gives 1; a ridge whose curvature
#: is the integration noise of the differences gives ~0)
FLAT = 0.25
#: residual evaluations per side of the weakest direction: the step, then Gauss-Newton corrections
#: across it with the fit's Jacobian (a one-dimensional profile: a ridge that curves in the fit's
#: log coordinates -- V_a + V_b constant -- leaves a straight step at once)
PROFILE_STEPS = 6


def _flat_direction(resid: Any, x: np.ndarray, J: np.ndarray, r: np.ndarray, cov: np.ndarray,
                    lo: np.ndarray, hi: np.ndarray) -> list[int]:
    """The parameters along the fit's weakest direction, if the cost is flat there (else none).

    The direction is the right singular vector ``v`` of ``J`` with the smallest singular value
    ``s``; the step ``d = 1.96 sqrt(v^T cov v)`` to where the 95 % interval ends along it.  A
    quadratic cost rises by ``(d s)^2 / 2`` there; where the cost profiled there (``x -+ d v``
    inside the bounds, then up to :data:`PROFILE_STEPS` Gauss-Newton steps across ``v``, until the
    cost settles or is shown flat) rises by less
    than :data:`FLAT` of that, the curvature was
    the differences' integration noise, not the data's, and the interval is false.  The
    parameters returned are those ``v`` moves by more than a third of its largest component.
    """
    if J.shape[1] < 2:
        return []
    _, svals, vt = np.linalg.svd(J, full_matrices=False)
    v, s = vt[-1], float(svals[-1])
    var = float(v @ cov @ v)
    if not (np.isfinite(var) and var > 0 and s > 0):
        return [int(i) for i in np.flatnonzero(np.abs(v) > np.abs(v).max() / 3)]
    d = 1.96 * math.sqrt(var)
    predicted = 0.5 * (d * s) ** 2
    c0 = 0.5 * float(r @ r)
    others = vt[:-1]
    j_perp = J @ others.T
    rises = []
    for sign in (1.0, -1.0):
        xt = np.clip(x + sign * d * v, lo, hi)
        step = float(np.linalg.norm(xt - x)) / d
        if step < 0.5:          # a bound in the way: that side says nothing
            continue
        best = math.inf
        for _ in range(PROFILE_STEPS):      # back onto a curved ridge: Gauss-Newton across v only
            rt = resid(xt)
            cost = 0.5 * float(rt @ rt)
            settled = best - cost < 0.05 * predicted * step ** 2
            best = min(best, cost)
            if settled or best - c0 < FLAT * predicted * step ** 2:
                break
            xt = np.clip(xt + others.T @ np.linalg.lstsq(j_perp, -rt, rcond=None)[0], lo, hi)
        rises.append((best - c0) / (predicted * step ** 2))
    if rises and max(rises) < FLAT:
        return [int(i) for i in np.flatnonzero(np.abs(v) > np.abs(v).max() / 3)]
    return []


def fit_records(lab: Lab, records: Sequence[Record], specs: Sequence[tuple[str, float, float]],
                weighting: str = "noise", max_evaluations: int = 40) -> FitResult:
    """Fit ``specs`` (path, lower, upper) of ``lab`` to every record at once (module docstring).

    Parameters
    ----------
    lab : Lab
        The lab as its file says; each record is simulated with its ``condition`` applied.
    records : sequence of Record
        The records, each with its condition.
    specs : sequence of (path, lower, upper)
        The shared parameters (SI bounds, ``0 < lower < upper``); no sensor offsets.
    weighting : {"noise", "spread"}
        As :func:`nonlinear.calibration.fit.fit`.
    max_evaluations : int
        Most residual evaluations the search may take (each one simulation per record).

    Returns
    -------
    FitResult
        ``params`` as :func:`~nonlinear.calibration.fit.fit` gives them; ``before`` / ``after`` keyed
        by :func:`record_key`; ``lab`` the fitted lab with the lab file's own conditions;
        ``evaluations`` every simulation run; ``model`` the fitted outputs under the same keys.
    """
    _check(lab, records, specs)
    paths = [p for p, _, _ in specs]
    logs = np.array([lo > 0 for _, lo, _ in specs], dtype=bool)
    lo = np.where(logs, np.log10(np.maximum([s[1] for s in specs], 1e-300)), [s[1] for s in specs])
    hi = np.where(logs, np.log10(np.maximum([s[2] for s in specs], 1e-300)), [s[2] for s in specs])

    def from_x(x: np.ndarray) -> np.ndarray:
        return np.where(logs, 10.0 ** np.where(logs, x, 0.0), x)

    x0_si = np.array([get_param(lab, p) for p in paths], dtype=float)
    x0 = np.clip(np.where(logs, np.log10(np.maximum(x0_si, 1e-300)), x0_si), lo + 1e-9, hi - 1e-9)
    names = [_fitted_signals(r.meas) for r in records]
    weights = [residual_weights(r.meas, ns, weighting) for r, ns in zip(records, names, strict=True)]
    count = [0]

    def outputs(values: dict[str, float]) -> list[dict[str, np.ndarray]]:
        count[0] += len(records)
        # (SciPy's differences between adaptive runs: at the tight tolerances, :data:`TIGHT_RTOL`)
        return [simulate_like(with_params(lab, {**values, **r.condition}), r.meas, rtol=TIGHT_RTOL,
                              atol_scale=TIGHT_ATOL_SCALE) for r in records]

    def stack(models: list[dict[str, np.ndarray]]) -> np.ndarray:
        return np.concatenate([(m[n] - r.meas.signals[n]) * w[n]
                               for r, m, ns, w in zip(records, models, names, weights, strict=True) for n in ns])

    def resid(x: np.ndarray) -> np.ndarray:
        try:
            return stack(outputs(dict(zip(paths, from_x(x).tolist(), strict=True))))
        except LabError:        # a trial value the lab cannot run with: a large residual
            return np.full(sum(r.meas.signals[n].size for r, ns in zip(records, names, strict=True) for n in ns),
                           1e3)

    before_models = outputs({})
    sol = least_squares(resid, x0, bounds=(lo, hi), method="trf", diff_step=DIFF_STEP, max_nfev=max_evaluations,
                        xtol=1e-6, ftol=1e-6)
    values = dict(zip(paths, from_x(sol.x).tolist(), strict=True))
    models = outputs(values)
    r_best = stack(models)
    groups, start = [], 0
    for r, ns in zip(records, names, strict=True):
        for g in time_groups(r.meas, ns):
            groups.append([(s + start, size) for s, size in g])
        start += sum(r.meas.signals[n].size for n in ns)
    try:
        cov = sandwich_covariance(sol.jac, r_best, groups, len(paths))
    except np.linalg.LinAlgError:
        cov = np.full((len(paths), len(paths)), np.inf)
    params, warnings = {}, []
    flat = _flat_direction(resid, sol.x, sol.jac, r_best, cov, lo, hi)
    for i in flat:
        cov[i, i] = math.inf
    if flat:
        warnings.append(f"{' and '.join(paths[i] for i in flat)} are not sized by these records: along the fit's "
                        f"weakest direction the cost stays flat where its local curvature says a 95 % interval "
                        f"ends, so each is given its whole fit range.")
    for i, p in enumerate(paths):
        sd = math.sqrt(cov[i, i]) if np.isfinite(cov[i, i]) and cov[i, i] >= 0 else math.inf
        xi = float(sol.x[i])
        lo95, hi95 = ((10 ** max(xi - 1.96 * sd, float(lo[i])), 10 ** min(xi + 1.96 * sd, float(hi[i]))) if logs[i]
                      else (max(xi - 1.96 * sd, float(lo[i])), min(xi + 1.96 * sd, float(hi[i]))))
        params[p] = {"value": values[p], "ci95": [float(lo95), float(hi95)], "initial": float(get_param(lab, p)),
                     "unit": param_decl(p).unit, "at_bound": bound_reached(xi, float(lo[i]), float(hi[i]))}
        if i not in flat and (not math.isfinite(sd) or (hi95 / lo95 > 10 if logs[i] else hi95 - lo95 > math.pi)):
            warnings.append(f"{p} is not identifiable from these records (95 % interval {lo95:.3g} .. {hi95:.3g} "
                            f"{param_decl(p).unit}).")
        if params[p]["at_bound"]:
            warnings.append(f"{p} ended at the edge of its range; widen it.")
    before, after, model = {}, {}, {}
    for i, (r, ns) in enumerate(zip(records, names, strict=True)):
        inputs = _commands(r.meas)
        for n in ns:
            k = record_key(n, i)
            t = r.meas.time_of(n)
            before[k] = residual_report(t, r.meas.signals[n], before_models[i][n], inputs, inputs_t=r.meas.t)
            after[k] = residual_report(t, r.meas.signals[n], models[i][n], inputs, inputs_t=r.meas.t)
            model[k] = models[i][n]
    return FitResult(params, with_params(lab, values), before, after, count[0], warnings, model=model)
