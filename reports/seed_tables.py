"""Our results laid out as the seed's Tables 3.1-3.2 and 3.3, the seed's values beside.

Tables 3.1-3.2 form: per case, the pressure ripple at the disturbed loadframe, the peak pressure
at the disturber, the minimum pressure in the system, the disturbed loadframe's tracking error,
the settling time, the peak pump flow and the cost.  The measures are read as
:func:`nonlinear.compare.compare` reads them: behind a filter a loadframe's pressure extremes and
the disturbed loadframe's ripple are taken on the filter's line side, where the seed's P_LF sits
(one sensor for both, issue 14 item 5).

Table 3.3 form: each filter's accumulator volume, orifice diameter, resistance R, capacitance C
and cutoff, ours in both conventions -- the gas-charged accumulator's C = V_gas/(n P) and the
seed's C = V/beta (Eq. 3.2.4).
"""

from __future__ import annotations

from typing import Any

from nonlinear.seed_reference import SEED_RESULTS
from reports.audit_table import applies as audit_applies
from reports.cases import Case
from reports.costs import dollars
from reports.document import Paragraph, Section, Table
from reports.formatting import DASH, fmt, si_and_us

__all__ = ["our_measures", "seed_results_section", "seed_filters_section", "MEASURES"]

#: measure key -> (column heading, display kind)
MEASURES: dict[str, tuple[str, str]] = {
    "ripple_lf2": ("pressure ripple at the disturbed loadframe", "pressure"),
    "peak_pressure": ("peak pressure at the disturber", "pressure"),
    "min_pressure": ("minimum pressure in the system", "pressure"),
    "error": ("error in position tracking [%]", "percent"),
    "settling_time": ("settling time [s]", "time"),
    "peak_pump_flow": ("peak flow demand from the HPU", "flow"),
    "cost": ("cost [$]", "cost"),
}


def our_measures(rep: dict[str, Any]) -> dict[str, float | None]:
    """The seed's measures from a :func:`nonlinear.check.run_check` report, as ``compare`` reads them.

    Parameters
    ----------
    rep : dict
        The report dict of ``run_check``.

    Returns
    -------
    dict
        Keys of :data:`nonlinear.seed_reference.SEED_RESULTS` (``ripple_lf2``, ``peak_pressure``,
        ``min_pressure``, ``error_min``, ``error_max``, ``settling_time``, ``peak_pump_flow``), SI.
    """
    m = rep["measures"]
    ex = dict(m["excursion"])
    for lf, side in m["line_side_excursion"].items():
        ex[lf] = side
    side = m["line_side_excursion"].get(rep["disturbed"], {})
    return {"ripple_lf2": side.get("ripple_amplitude", m["ripple_amplitude"]),
            "peak_pressure": ex[rep["disturber"]]["max"],
            "min_pressure": min(e["min"] for e in ex.values()),
            "error_min": m["tracking_error_min_percent"], "error_max": m["tracking_error_max_percent"],
            "settling_time": m["settling_time"], "peak_pump_flow": m["peak_pump_flow"]}


def _row(values: dict[str, float | None]) -> tuple[str, ...]:
    cells = []
    for key, (_, kind) in MEASURES.items():
        if key == "error":
            lo, hi = values.get("error_min"), values.get("error_max")
            cells.append(DASH if lo is None or hi is None else f"{hi:+.2f} / {lo:+.2f}")
        elif kind == "cost":
            cells.append(dollars(values.get("cost")))
        elif kind == "time":
            v = values.get(key)
            cells.append(DASH if v is None else f"{v:.3g}")
        else:
            cells.append(si_and_us(values.get(key), kind, 3))
    return tuple(cells)


def seed_results_section(cases: list[Case], costs: dict[str, dict[str, Any]]) -> Section:
    """Our nonlinear results as the seed's Tables 3.1-3.2, the seed's beside for its own cases.

    Parameters
    ----------
    cases : list of Case
        The base lab first, then the designs.
    costs : dict
        :func:`reports.costs.costs_of` of ``cases``.

    Returns
    -------
    Section
        One table: an "ours" row per lab and a "seed" row under each of the seed's own cases.
    """
    sec = Section("seed_results")
    rows = []
    missing = []
    for c in cases:
        seed = SEED_RESULTS.get(c.seed_key or "")
        if c.check is not None:
            ours: dict[str, float | None] = dict(our_measures(c.check))
            cost = costs.get(c.name, {})
            ours["cost"] = cost.get("total") if not c.is_base else None
            rows.append((c.name, "ours", *_row(ours)))
        else:
            missing.append(f"{c.name}: {c.check_error}")
        if seed is not None:
            rows.append(("" if c.check is not None else c.name, "seed", *_row(seed)))
    seedish = any(c.seed_key for c in cases) or audit_applies(cases[0].lab)
    if rows:
        sec.blocks.append(Table(
            "Comparison of crosstalk reduction (the seed's Tables 3.1 and 3.2)" if seedish
            else "Crosstalk measures of every case",
            ("case", "", *(h for h, _ in MEASURES.values())), tuple(rows),
            note="Pressures SI with psi beside; error as max / min in % of the command amplitude; settling "
                 "time of the HPU pressure back into 2 % of the set pressure after the step. Behind a filter "
                 "the disturber's peak and the minimum are read on the filter's line side"
                 + (", where the seed measures" if seedish else "") + "; the ripple at the disturbed "
                 "loadframe's own node. A dash: not given or not applicable (the base lab costs nothing)."))
    for m in missing:
        sec.blocks.append(Paragraph(f"No time-domain result for {m}"))
    if seedish and not any(c.seed_key for c in cases):
        sec.blocks.append(Paragraph("None of these labs is one of the seed's cases, so no seed values stand "
                                    "beside ours."))
    return sec


def _join(values: list[str]) -> str:
    return " + ".join(values) if values else DASH


def _filter_row(case: Case, flt: dict[str, Any]) -> tuple[str, ...]:
    stages = flt["stages"]
    lab = case.lab
    vol = []
    for st in stages:
        accs = [a for a in lab.accumulators if a.side == "pressure" and a.ports[0] == st["node"]]
        vol.append(f"{sum(a.volume for a in accs) / 3.785411784e-3:.3g}")
    dia = [f"{st['orifice_diameter'] * 1e3:.4g}" for st in stages if st["orifice"]]
    res = [fmt(st["resistance"], 3) for st in stages if st["orifice"]]
    c_gas = [fmt(st["capacitance_gas"], 3) for st in stages]
    c_seed = [fmt(st["capacitance_seed"], 3) for st in stages]
    gas, seed = flt.get("isolated_gas") or {}, flt.get("isolated_seed") or {}
    eq = seed.get("seed_eq_3_2_6_hz") or seed.get("seed_eq_3_2_2_hz")
    return (case.name, flt["loadframe"], flt["kind"], _join(vol), _join(dia), _join(res), _join(c_gas),
            _join(c_seed), fmt(gas.get("cutoff_3db_hz"), 3), fmt(seed.get("cutoff_3db_hz"), 3), fmt(eq, 3))


def seed_filters_section(cases: list[Case]) -> Section:
    """Each lab's filters as the seed's Table 3.3: volume, diameter, R, C and cutoff.

    Parameters
    ----------
    cases : list of Case
        The base lab first, then the designs.

    Returns
    -------
    Section
        One table, ours in both conventions (gas-law C and the seed's C = V/beta).
    """
    sec = Section("seed_filters")
    rows: list[tuple[str, ...]] = []
    for c in cases:
        merged: dict[tuple[str, ...], list[str]] = {}
        for flt in c.analysis["filters"]:
            row = _filter_row(c, flt)
            merged.setdefault(row[:1] + row[2:], []).append(row[1])
        rows += [(key[0], ", ".join(lfs), *key[1:]) for key, lfs in merged.items()]
    if not rows:
        sec.blocks.append(Paragraph("None of these labs has a filter (an orifice or accumulator in front of "
                                    "a loadframe)."))
        return sec
    seedish = any(c.seed_key for c in cases) or audit_applies(cases[0].lab)
    sec.blocks.append(Table(
        "Comparison of resistance and capacitance (the seed's Table 3.3)" if seedish
        else "Resistance, capacitance and cutoff of every filter",
        ("case", "loadframe", "filter", "accumulator [gal]", "orifice [mm]", "R [kg/(m\u2074\u00b7s)]",
         "C gas-law [m\u00b3/Pa]", "C seed V/\u03b2 [m\u00b3/Pa]", "fc gas-law [Hz]", "fc seed C [Hz]",
         "seed formula, seed C [Hz]"),
        tuple(rows),
        note="Loadframes whose filters are alike share a row. One value per stage, from the tap to the "
             "loadframe. R is the orifice's small-signal resistance "
             "at its operating flow (kg/(m\u2074 s) = Pa s/m\u00b3). fc: the exact -3 dB frequency of the "
             "isolated ladder. Seed formula: Eq. 3.2.2, 1/(2\u03c0 R C), for one stage; Eq. 3.2.6, "
             "1/(2\u03c0 \u221a(R1 R2 C1 C2)), for two (a natural frequency, not the -3 dB point)."))
    return sec
