"""The linear summary of each lab: filters, attenuation at the ripple frequency, crosstalk, margins.

Everything here is read from :func:`linhydro.analysis.analyze` (kept on each
:class:`reports.cases.Case`); this module only lays it out.
"""

from __future__ import annotations

from typing import Any

from reports.cases import Case
from reports.document import Bullets, Paragraph, Section, Subheading, Table
from reports.formatting import DASH, fmt, si_and_us

__all__ = ["linear_section", "filter_rows"]


def _db(x: float | None) -> str:
    return DASH if x is None else f"{x:.1f} dB"


def _hz(x: float | None) -> str:
    return DASH if x is None else f"{x:.3g} Hz"


def filter_rows(res: dict[str, Any]) -> list[tuple[str, ...]]:
    """One row per filter: cutoffs (gas-law and seed C), attenuation at the ripple frequency.

    Parameters
    ----------
    res : dict
        ``to_json_ready(analyze(lab))``.

    Returns
    -------
    list of tuple of str
        Loadframe, filter, the two -3 dB cutoffs, the isolated attenuations, the in-lab insertion losses.
    """
    rows = []
    for flt in res["filters"]:
        gas, seed = flt.get("isolated_gas") or {}, flt.get("isolated_seed") or {}
        path = f"{flt['tap']} \u2192 " + " \u2192 ".join(st["node"] for st in flt["stages"] if st["orifice"])
        where = flt["kind"] + ("" if flt["kind"] == "close-coupled" else f" ({path})")
        rows.append((
            flt["loadframe"], where,
            _hz(gas.get("cutoff_3db_hz")), _hz(seed.get("cutoff_3db_hz")),
            f"{_db(gas.get('attenuation_at_ripple_db'))} / {_db(seed.get('attenuation_at_ripple_db'))}"
            if gas else DASH,
            _db(flt.get("insertion_loss_tap_db")), _db(flt.get("insertion_loss_loadframe_db")),
        ))
    return rows


def _crosstalk_rows(res: dict[str, Any]) -> list[tuple[str, ...]]:
    ct = res.get("crosstalk") or {}
    rows = []
    for g in ct.get("gains", []):
        db = g["command_to_error_db"]
        err = "none (below -300 dB)" if db is None or db < -300 else f"{db:.1f} dB ({g['command_to_error']:.3g} m/m)"
        rows.append((f"{g['from']} \u2192 {g['to']}", err, si_and_us(g["demand_to_pressure"], "resistance", 3)))
    return rows


def _ripple_rows(res: dict[str, Any], nodes: list[str]) -> list[tuple[str, ...]]:
    ct = res.get("crosstalk") or {}
    rows = []
    for r in ct.get("ripple", []):
        amps = r["pressure_amplitude"]
        rows.append((r["source"], f"{r['frequency_hz']:g} Hz", si_and_us(r["flow_amplitude"], "flow", 3),
                     *(si_and_us(amps.get(n), "pressure", 3) for n in nodes)))
    return rows


def _margin_rows(res: dict[str, Any]) -> list[tuple[str, ...]]:
    rows = []
    for m in res["margins"]:
        gm = "infinite" if m["gain_margin_db"] is None else f"{m['gain_margin_db']:.1f} dB"
        pm = "infinite" if m["phase_margin_deg"] is None else f"{m['phase_margin_deg']:.1f}\u00b0"
        rows.append((m["loop"], gm, pm, _hz(m["gain_crossover_hz"]),
                     "stable" if m["closed_loop_stable"] else "UNSTABLE"))
    return rows


def _case_blocks(case: Case) -> list[Any]:
    res = case.analysis
    f_r = res["settings"]["ripple_frequency_hz"]
    blocks: list[Any] = [Subheading(f"{case.name}: {case.lab.name}")]
    fr = filter_rows(res)
    if fr:
        blocks.append(Table(
            "Filters", ("loadframe", "filter", "-3 dB, gas-law C", "-3 dB, seed C = V/\u03b2",
                        f"isolated filter at {fmt(f_r)} Hz (gas / seed C)",
                        f"in the lab at {fmt(f_r)} Hz: at the line tap", "at the loadframe"),
            tuple(fr),
            note="Isolated: the filter alone, fed from a stiff pressure source, output open (the seed's "
                 "Eqs. 3.2.2, 3.2.6); the -3 dB columns are its exact half-power points. The seed's Eq. 3.2.6 "
                 "is a 2-stage filter's natural frequency, not a -3 dB point: 2.67 times it for equal stages. "
                 "In the lab: how much less of the loadframe's own flow ripple reaches "
                 "the hardline tap, and its own supply node, than with the filter removed."))
    else:
        blocks.append(Paragraph("No filter: no orifice or accumulator in front of any loadframe."))
    if f_r:
        rows = _crosstalk_rows(res)
        if rows:
            blocks.append(Table(f"Crosstalk at the {f_r:g} Hz ripple",
                                ("from \u2192 to", "command \u2192 position error",
                                 "flow demand \u2192 supply pressure"), tuple(rows)))
        nodes = [case.lab.pump.name] + [lf.name for lf in case.lab.loadframes]
        rows = _ripple_rows(res, nodes)
        if rows:
            blocks.append(Table("Pressure ripple the sine loadframe's flow harmonics make (linear prediction)",
                                ("source", "harmonic", "flow amplitude", *(f"at {n}" for n in nodes)),
                                tuple(rows),
                                note="Amplitudes. A 4-way valve draws supply flow whichever way the piston "
                                     "moves, so a sine of f draws harmonics at 2f, 4f, 6f (seed 2.3)."))
    else:
        blocks.append(Paragraph("No ripple frequency: the lab has no sine command and states none."))
    blocks.append(Table("Loop margins", ("loop", "gain margin", "phase margin", "gain crossover", "closed loop"),
                        tuple(_margin_rows(res)),
                        note="Thin: gain margin under 6 dB or phase margin under 30\u00b0 (the usual servo rule)."))
    unstable = (res.get("resonances") or {}).get("unstable") or []
    if unstable:
        blocks.append(Table("Unstable modes", ("frequency", "damping", "part (largest participation)", "loop"),
                            tuple((_hz(u.get("frequency_hz", u.get("corner_frequency_hz"))),
                                   DASH if u.get("damping") is None else f"{u['damping']:.3g}",
                                   u["part"], u.get("loop") or DASH) for u in unstable),
                            note="Every unstable pole of the lumped network, whatever its frequency; its loop is "
                                 "the one whose gains move it most."))
    warnings = res["warnings"]
    blocks.append(Bullets(tuple(warnings)) if warnings else Paragraph("Warnings: none."))
    return blocks


def linear_section(cases: list[Case]) -> Section:
    """Filters, attenuation at the ripple frequency, crosstalk gains, margins and warnings of each lab.

    Parameters
    ----------
    cases : list of Case
        The base lab first, then the designs.

    Returns
    -------
    Section
        The "Linear summary" section, one group of tables per lab.
    """
    sec = Section("linear")
    sec.blocks.append(Paragraph(
        "Small-signal analysis at each lab's operating point: exact distributed lines, gas-law accumulator "
        "compliance C = V_gas/(n P) at the node pressures of the mean flows the loadframes draw, orifices "
        "linearised at their operating flow."))
    for case in cases:
        sec.blocks += _case_blocks(case)
    return sec
