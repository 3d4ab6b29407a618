"""Our nonlinear results for the seed's baseline and six mitigation cases, beside the seed's.

    python -m nonlinear.compare [--rtol 1e-5]

Prints one row per case and measure: the seed's value (Tables 3.1, 3.2; section 2.3), ours from the
physically consistent ``seed_*`` example, and ours from its ``seed_simscape_*`` twin -- the same lab
with the two settings the seed's Simscape model left open calibrated to its results (the valve's
flow, to LF1's 78 gpm, and a pump PID without anti-wind-up; ``tools/calibrate_seed_simscape.py``).
Where each pressure is read: at the seed's sensors.  The seed's P_LF1 and P_LF2 sit "at the point
of connection of the loadframe and the hardline" (section 3.3.1, Fig. 2.21): behind a filter
that is the filter's line side, the node its first orifice hangs from (:func:`seed_sensor_nodes`;
without an orifice, close-coupled or bare, the loadframe's own node).  The disturber's peak, the
minimum and the disturbed loadframe's 20 Hz ripple are all read there, one sensor per loadframe
(behind the orifice the drop of LF1's step flow would read far lower, and LF2's ripple 3-5 times
higher, than the seed's sensor saw).  The ordering of the methods is a result to read off this
table, not an assumption.
"""

from __future__ import annotations

import argparse
from typing import Any

from linhydro.filters import find_filters
from linhydro.lab import Lab, load_lab
from nonlinear.check import baseline_roles, run_check
from nonlinear.measures import Traces, ripple_amplitude
from nonlinear.seed_reference import SEED_RESULTS

__all__ = ["compare", "format_table", "linear_vs_nonlinear", "seed_measures", "seed_sensor_nodes",
           "simscape_name"]

_PSI = 6894.757293168361


def simscape_name(case: str) -> str:
    """The ``seed_simscape_*`` twin of a ``seed_*`` example."""
    return case.replace("seed_", "seed_simscape_", 1)


def seed_sensor_nodes(lab: Lab) -> dict[str, str]:
    """The node each loadframe's seed pressure sensor (P_LF1, P_LF2) reads.

    Parameters
    ----------
    lab : Lab
        The lab.

    Returns
    -------
    dict
        Loadframe name -> node: the line side of its filter (the node its first orifice hangs
        from) if an orifice stands in front of it, else its own supply node.
    """
    out = {lf.name: lf.ports[0] for lf in lab.loadframes}
    for flt in find_filters(lab):
        out[flt.loadframe] = flt.tap
    return out


def seed_measures(case: str, rtol: float) -> dict[str, float]:
    """The seed's measures of one example, from our nonlinear run, read at the seed's sensors.

    The ripple, the disturber's peak and the minimum are read at :func:`seed_sensor_nodes` (the
    minimum also at the HPU); the tracking error, settling time and pump flow as
    :func:`nonlinear.measures.crosstalk_measures` gives them.
    """
    lab = load_lab(case)
    rep, sim = run_check(lab, rtol=rtol)
    m = rep["measures"]
    sensor = seed_sensor_nodes(lab)
    ex = dict(m["excursion"])
    for lf, side in m["line_side_excursion"].items():
        ex[lf] = side
    # the disturbed loadframe's 20 Hz ripple at its sensor, over the same pre-step window and by
    # the same lock-in as crosstalk_measures' (which reads the loadframe's own node)
    r0, r1 = m["reference_window"]
    node = sensor[rep["disturbed"]]
    ripple = ripple_amplitude(Traces(sim.t, sim.signals), f"{node}.pressure", r0, r1, m["ripple_frequency"])
    return {"ripple_lf2": ripple, "peak_pressure": ex[rep["disturber"]]["max"],
            "min_pressure": min(e["min"] for e in ex.values()), "error_min": m["tracking_error_min_percent"],
            "error_max": m["tracking_error_max_percent"], "settling_time": m["settling_time"],
            "peak_pump_flow": m["peak_pump_flow"]}


def compare(rtol: float = 1e-5, simscape: bool = True) -> list[dict[str, Any]]:
    """Run every seed example (and its Simscape twin); rows of (case, measure, seed, ours, simscape)."""
    rows = []
    for case, seed in SEED_RESULTS.items():
        ours = seed_measures(case, rtol)
        sim = seed_measures(simscape_name(case), rtol) if simscape else {}
        lab = load_lab(case)
        sensor = seed_sensor_nodes(lab)
        disturber, disturbed, _, _ = baseline_roles(lab)
        at = {"ripple_lf2": sensor[disturbed], "peak_pressure": sensor[disturber]}
        for key, val in ours.items():
            rows.append({"case": case, "measure": key, "seed": seed.get(key), "ours": val,
                         "simscape": sim.get(key), "at": at.get(key, "")})
    return rows


def linear_vs_nonlinear(rows: list[dict[str, Any]]) -> str:
    """Each design's ripple attenuation at the disturbed loadframe's seed sensor: linear vs nonlinear.

    Attenuation = 20 log10(ripple of the design / ripple of the baseline), the linear ripple from
    :func:`linhydro.ripple_prediction.ripple_prediction` at twice the sine frequency, both read at the node
    :func:`seed_sensor_nodes` gives (the filter's line side behind an orifice).
    """
    import math

    from linhydro.network import Network
    from linhydro.ripple_prediction import ripple_prediction

    nl = {r["case"]: r["ours"] for r in rows if r["measure"] == "ripple_lf2"}
    lin = {}
    for case in nl:
        lab = load_lab(case)
        sine = next(lf for lf in lab.loadframes if hasattr(lf.command, "frequency"))
        pred = [r for r in ripple_prediction(Network(lab)) if r["source"] == sine.name]
        lin[case] = pred[0]["pressure_amplitude"][seed_sensor_nodes(lab)[sine.name]]
    base = "seed_baseline"
    out = [f"{'case':<28}{'linear [psi]':>13}{'nonlinear':>11}{'att. lin [dB]':>15}{'att. nl [dB]':>14}"
           f"{'diff [dB]':>11}"]
    for case in nl:
        a_l = 20 * math.log10(lin[case] / lin[base])
        a_n = 20 * math.log10(nl[case] / nl[base])
        out.append(f"{case:<28}{lin[case] / _PSI:>13.3g}{nl[case] / _PSI:>11.3g}{a_l:>15.1f}{a_n:>14.1f}"
                   f"{a_n - a_l:>11.1f}")
    return "\n".join(out) + "\n"


def format_table(rows: list[dict[str, Any]]) -> str:
    """Fixed-width text, pressures in psi, flows in gpm."""
    conv = {"ripple_lf2": (1 / _PSI, "psi"), "peak_pressure": (1 / _PSI, "psi"),
            "min_pressure": (1 / _PSI, "psi"), "peak_pump_flow": (15850.32, "gpm"),
            "error_min": (1.0, "%"), "error_max": (1.0, "%"), "settling_time": (1.0, "s")}
    out = [f"{'case':<28}{'measure':<16}{'seed':>10}{'ours':>10}{'Simscape':>10}  unit  read at"]
    for r in rows:
        f, unit = conv[r["measure"]]
        cols = ["-" if r.get(k) is None else f"{r[k] * f:.4g}" for k in ("seed", "ours", "simscape")]
        out.append((f"{r['case']:<28}{r['measure']:<16}" + "".join(f"{c:>10}" for c in cols)
                    + f"  {unit:<4}  {r.get('at', '')}").rstrip())
    return "\n".join(out) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description="Our nonlinear results beside the seed's Tables 3.1-3.2.")
    ap.add_argument("--rtol", type=float, default=1e-5)
    ap.add_argument("--no-simscape", action="store_true", help="skip the seed_simscape_* twins")
    args = ap.parse_args()
    rows = compare(args.rtol, simscape=not args.no_simscape)
    print(format_table(rows), end="")
    print()
    print("Ripple at the disturbed loadframe's seed sensor (read at, above), 20 Hz: linear prediction against "
          "the nonlinear run")
    print(linear_vs_nonlinear(rows), end="")


if __name__ == "__main__":
    main()
