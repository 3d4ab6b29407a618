"""Our nonlinear results for the seed's baseline and six mitigation cases, beside the seed's.

    python -m nonlinear.compare [--rtol 1e-5]

Prints one row per case and measure: the seed's value (Tables 3.1, 3.2; section 2.3), ours from the
physically consistent ``seed_*`` example, and ours from its ``seed_simscape_*`` twin -- the same lab
with the two settings the seed's Simscape model left open calibrated to its results (the valve's
flow, to LF1's 78 gpm, and a pump PID without anti-wind-up; ``tools/calibrate_seed_simscape.py``).
Pressures of a loadframe behind a filter are read on the filter's line side, where the seed's
P_LF sits (behind the orifice the drop of LF1's step flow would read far lower); the ripple is
read at the disturbed loadframe's own node.  The ordering of the methods is a result to read off
this table, not an assumption.
"""

from __future__ import annotations

import argparse
from typing import Any

from linhydro.lab import load_lab
from nonlinear.check import run_check
from nonlinear.seed_reference import SEED_RESULTS

__all__ = ["compare", "format_table", "linear_vs_nonlinear", "seed_measures", "simscape_name"]

_PSI = 6894.757293168361


def simscape_name(case: str) -> str:
    """The ``seed_simscape_*`` twin of a ``seed_*`` example."""
    return case.replace("seed_", "seed_simscape_", 1)


def seed_measures(case: str, rtol: float) -> dict[str, float]:
    """The seed's measures of one example, from our nonlinear run."""
    rep, _ = run_check(load_lab(case), rtol=rtol)
    m = rep["measures"]
    # the seed's P_LF1 / P_LF2 sit on the hardline: behind a filter, read its line-side node
    ex = dict(m["excursion"])
    for lf, side in m["line_side_excursion"].items():
        ex[lf] = side
    return {"ripple_lf2": m["ripple_amplitude"], "peak_pressure": ex[rep["disturber"]]["max"],
            "min_pressure": min(e["min"] for e in ex.values()), "error_min": m["tracking_error_min_percent"],
            "error_max": m["tracking_error_max_percent"], "settling_time": m["settling_time"],
            "peak_pump_flow": m["peak_pump_flow"]}


def compare(rtol: float = 1e-5, simscape: bool = True) -> list[dict[str, Any]]:
    """Run every seed example (and its Simscape twin); rows of (case, measure, seed, ours, simscape)."""
    rows = []
    for case, seed in SEED_RESULTS.items():
        ours = seed_measures(case, rtol)
        sim = seed_measures(simscape_name(case), rtol) if simscape else {}
        for key, val in ours.items():
            rows.append({"case": case, "measure": key, "seed": seed.get(key), "ours": val,
                         "simscape": sim.get(key)})
    return rows


def linear_vs_nonlinear(rows: list[dict[str, Any]]) -> str:
    """Each design's ripple attenuation at the disturbed loadframe: linear prediction vs nonlinear.

    Attenuation = 20 log10(ripple of the design / ripple of the baseline), the linear ripple from
    :func:`linhydro.ripple.ripple_prediction` at twice the sine frequency.
    """
    import math

    from linhydro.network import Network
    from linhydro.ripple import ripple_prediction

    nl = {r["case"]: r["ours"] for r in rows if r["measure"] == "ripple_lf2"}
    lin = {}
    for case in nl:
        lab = load_lab(case)
        sine = next(lf for lf in lab.loadframes if hasattr(lf.command, "frequency"))
        pred = [r for r in ripple_prediction(Network(lab)) if r["source"] == sine.name]
        lin[case] = pred[0]["pressure_amplitude"][sine.ports[0]]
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
    out = [f"{'case':<28}{'measure':<16}{'seed':>10}{'ours':>10}{'Simscape':>10}  unit"]
    for r in rows:
        f, unit = conv[r["measure"]]
        cols = ["-" if r.get(k) is None else f"{r[k] * f:.4g}" for k in ("seed", "ours", "simscape")]
        out.append(f"{r['case']:<28}{r['measure']:<16}" + "".join(f"{c:>10}" for c in cols) + f"  {unit}")
    return "\n".join(out) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description="Our nonlinear results beside the seed's Tables 3.1-3.2.")
    ap.add_argument("--rtol", type=float, default=1e-5)
    ap.add_argument("--no-simscape", action="store_true", help="skip the seed_simscape_* twins")
    args = ap.parse_args()
    rows = compare(args.rtol, simscape=not args.no_simscape)
    print(format_table(rows), end="")
    print()
    print("Ripple at the disturbed loadframe, 20 Hz: linear prediction against the nonlinear run")
    print(linear_vs_nonlinear(rows), end="")


if __name__ == "__main__":
    main()
