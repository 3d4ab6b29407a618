"""What the loop found, as a maintenance engineer reads it: in the data's units, beside the lab's value.

Each accepted effect becomes a :class:`Finding`: its value and 95 % interval in the unit the data
were recorded in (bar for data in bar: :attr:`nonlinear.calibration.data.Measurements.units`),
beside

* the **lab's value**: what the lab file declared before any calibration -- where the lab file is
  itself a calibrated one (``linhydro calibrate`` writes each fitted value as a ``[[choice]]``
  with its ``seed``), that seed, i.e. the label;
* the **calibrated value**: where the loop started from -- the lab after the fit step, or the
  lab file's value itself under ``--no-fit`` (then the two are one and are given once);

the **ratio** found / calibrated with its interval (the interval divided by the calibrated value),
and one sentence: "the gas precharge at accumulator acc has fallen to about 100 bar (95 %:
94-106), 0.85 (0.80-0.90) of its calibrated 117 bar; the lab file says 130 bar".  Readings the
data cannot tell apart from it (within :data:`nonlinear.calibration.effects.BIC_ALIKE`) are given
in the same finding.  Where those readings are the data's to tie, physics names the finding
(:func:`nonlinear.calibration.effects.choose`): the reading inside the range its prior expects
comes first, and each reading outside one says so ("..., less likely: outside the 1-1.4 physics
expects: ...").
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

from linhydro.errors import LabError
from linhydro.lab import Lab
from linhydro.units import to_si
from nonlinear.calibration.data import Measurements
from nonlinear.calibration.fit import offset_signal
from nonlinear.calibration.paths import get_param, param_decl

__all__ = ["Finding", "findings", "display_unit", "signal_unit", "label_value", "fmt"]

#: a parameter's display kind -> the quantity of the signals whose unit it is shown in
_KIND_QUANTITY = {"pressure": "pressure", "flow": "flow", "length": "position"}


@dataclass(frozen=True)
class Finding:
    """One accepted effect in the data's units (module docstring); values SI, ``scale`` SI per ``unit``."""

    effect: str
    path: str
    where: str
    unit: str
    scale: float
    lab_value: float
    calibrated_value: float
    value: float
    ci95: tuple[float, float]
    ratio: float | None
    ratio_ci95: tuple[float, float] | None
    at_bound: str
    sentence: str
    readings: list[dict[str, Any]] = field(default_factory=list)
    implausible: str = ""       # why its value is outside the range physics expects ("" inside, or no prior)

    def shown(self, x: float) -> str:
        """``x`` [SI] in this finding's unit, three significant figures."""
        return fmt(x / self.scale)

    def as_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (values SI, plus ``unit`` and ``scale``)."""
        return asdict(self)


def fmt(x: float) -> str:
    """Three significant figures, without an exponent between 1e-3 and 1e5."""
    if not math.isfinite(x):
        return "unbounded"
    if x == 0:
        return "0"
    if 1e-3 <= abs(x) < 1e5:
        digits = max(0, 2 - int(math.floor(math.log10(abs(x)))))
        return f"{round(x, digits):.{digits}f}"
    return f"{x:.3g}"


def display_unit(path: str, meas: Measurements) -> tuple[str, float]:
    """(unit, SI per unit) to show the parameter at ``path`` in: the data's, where a signal carries it.

    A sensor offset is shown in its own signal's unit; a pressure (a precharge, a bulk modulus) in
    the unit of the data's pressure signals, a flow in their flow signals', a length in their
    positions'; anything else in its SI unit.
    """
    decl = param_decl(path)
    sig = offset_signal(path)
    if sig is not None:
        candidates = [meas.units[sig]] if sig in meas.units else []
    else:
        qty = _KIND_QUANTITY.get(decl.kind)
        candidates = [u for n, u in meas.units.items() if qty and n.rpartition(".")[2] == qty]
    for unit in candidates:
        try:
            return unit, to_si(f"1 {unit}", decl.unit, path)
        except LabError:
            continue
    return decl.unit, 1.0


def signal_unit(name: str, meas: Measurements) -> tuple[str, float]:
    """(unit, SI per unit) the signal ``name`` was recorded in (its SI unit where the data do not say)."""
    from linhydro.transducer import QUANTITY_UNITS

    si = QUANTITY_UNITS.get(name.rpartition(".")[2], "")
    unit = meas.units.get(name)
    if unit:
        try:
            return unit, to_si(f"1 {unit}", si, name)
        except LabError:
            pass
    return si, 1.0


def label_value(lab: Lab, path: str) -> float:
    """The value ``lab`` declared at ``path`` before any calibration [SI] (module docstring)."""
    decl = param_decl(path)
    for c in lab.raw.get("choice", []) or []:
        if isinstance(c, Mapping) and str(c.get("parameter", "")).split(" (")[0] == path:
            try:
                return to_si(str(c.get("seed", "")), decl.unit, path)
            except LabError:        # "not declared": the calibration found it; no label
                continue
    return get_param(lab, path)


def _place(path: str) -> str:
    parts = path.split(".")
    if parts[0] == "fluid":
        return "in the oil"
    if parts[0] == "hpu":
        return "at the HPU"
    if parts[0] == "transducer":
        return f"of the {parts[1].replace(':', '.')} transducer"
    return f"at {parts[0]} {parts[1]}"


def _ratio(value: float, ci: Sequence[float], ref: float) -> tuple[float | None, tuple[float, float] | None]:
    if ref == 0 or not math.isfinite(ref):
        return None, None
    return value / ref, (float(ci[0]) / ref, float(ci[1]) / ref)


def _sentence(f: Finding, description: str) -> str:
    v, (lo, hi) = f.shown(f.value), (f.shown(f.ci95[0]), f.shown(f.ci95[1]))
    unit = f" {f.unit}" if f.unit else ""
    what = f"the {f.effect} {f.where}"
    if f.ratio is None:
        out = f"{what} is {v}{unit} (95 %: {lo} to {hi}) where the lab has {f.shown(f.calibrated_value)}{unit}"
    else:
        rlo, rhi = f.ratio_ci95 or (math.nan, math.nan)
        verb = "has fallen to about" if rhi < 1 else "has risen to about" if rlo > 1 else "is about"
        same = math.isclose(f.lab_value, f.calibrated_value, rel_tol=1e-9)
        ref = "the lab file's" if same else "its calibrated"
        out = (f"{what} {verb} {v}{unit} (95 %: {lo}-{hi}), {f.ratio:.2f} ({rlo:.2f}-{rhi:.2f}) of {ref} "
               f"{f.shown(f.calibrated_value)}{unit}")
        if not same:
            out += f"; the lab file says {f.shown(f.lab_value)}{unit}"
    if f.at_bound:
        out += f" -- at the {f.at_bound} end of its plausible range, so it stands in for more than {description}"
    if f.implausible:
        out += f" -- {f.implausible}"
    for r in f.readings:
        out += (f"; the data explain it as well by the {r['effect']} {_place(r['path'])} at {r['shown']} "
                f"(95 %: {r['shown_ci95'][0]}-{r['shown_ci95'][1]})")
        if r.get("implausible") and not f.implausible:
            out += f", less likely: {r['implausible']}"
    return out[0].upper() + out[1:] + "."


def findings(lab: Lab, start: Lab, accepted: Sequence[Mapping[str, Any]], meas: Measurements) -> list[Finding]:
    """The accepted effects of a trace as findings (module docstring).

    Parameters
    ----------
    lab : Lab
        The lab as its file says (its values, or its ``[[choice]]`` seeds, are the lab's values).
    start : Lab
        The lab the loop started from (after the fit step; ``lab`` itself under ``--no-fit``).
    accepted : sequence of dict
        :attr:`nonlinear.calibration.effects.TraceResult.accepted`.
    meas : Measurements
        The data (their units are the findings').

    Returns
    -------
    list of Finding
    """
    out = []
    for a in accepted:
        path = a["path"]
        unit, scale = display_unit(path, meas)
        labv, cal = label_value(lab, path), get_param(start, path)
        ratio, rci = _ratio(float(a["value"]), a["ci95"], cal)
        readings = []
        for alt in a.get("alternatives", []):
            u2, s2 = display_unit(alt["path"], meas)
            readings.append({"effect": alt["effect"], "path": alt["path"], "value": alt["value"],
                             "ci95": list(alt["ci95"]), "unit": u2, "bic": alt.get("bic"),
                             "implausible": alt.get("implausible", ""),
                             "shown": f"{fmt(alt['value'] / s2)}{' ' + u2 if u2 else ''}",
                             "shown_ci95": [fmt(alt["ci95"][0] / s2), fmt(alt["ci95"][1] / s2)]})
        f = Finding(a["effect"], path, _place(path), unit, scale, labv, cal, float(a["value"]),
                    (float(a["ci95"][0]), float(a["ci95"][1])), ratio, rci, a.get("at_bound", ""), "", readings,
                    a.get("implausible", ""))
        out.append(Finding(**{**f.__dict__, "sentence": _sentence(f, a.get("description", a["effect"]))}))
    return out
