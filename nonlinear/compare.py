"""Our nonlinear results for the seed's baseline and six mitigation cases, beside the seed's.

    python -m nonlinear.compare [--rtol 1e-5]

Prints one row per case and measure: the seed's value (Tables 3.1, 3.2; section 2.3), ours, and
the ratio.  The ordering of the methods is a result to read off this table, not an assumption.
"""

from __future__ import annotations

import argparse
from typing import Any

from linhydro.lab import load_lab
from nonlinear.check import run_check
from nonlinear.seed_reference import SEED_RESULTS

__all__ = ["compare", "format_table"]

_PSI = 6894.757293168361


def compare(rtol: float = 1e-5) -> list[dict[str, Any]]:
    """Run every seed example; rows of (case, measure, seed, ours)."""
    rows = []
    for case, seed in SEED_RESULTS.items():
        rep, _ = run_check(load_lab(case), rtol=rtol)
        m = rep["measures"]
        ours = {"ripple_lf2": m["ripple_amplitude"], "peak_pressure": m["peak_pressure"],
                "min_pressure": m["min_pressure"], "error_min": m["tracking_error_min_percent"],
                "error_max": m["tracking_error_max_percent"], "settling_time": m["settling_time"],
                "peak_pump_flow": m["peak_pump_flow"]}
        for key, val in ours.items():
            rows.append({"case": case, "measure": key, "seed": seed.get(key), "ours": val})
    return rows


def format_table(rows: list[dict[str, Any]]) -> str:
    """Fixed-width text, pressures in psi, flows in gpm."""
    conv = {"ripple_lf2": (1 / _PSI, "psi"), "peak_pressure": (1 / _PSI, "psi"),
            "min_pressure": (1 / _PSI, "psi"), "peak_pump_flow": (15850.32, "gpm"),
            "error_min": (1.0, "%"), "error_max": (1.0, "%"), "settling_time": (1.0, "s")}
    out = [f"{'case':<28}{'measure':<16}{'seed':>12}{'ours':>12}  unit"]
    for r in rows:
        f, unit = conv[r["measure"]]
        s = "-" if r["seed"] is None else f"{r['seed'] * f:.4g}"
        o = "-" if r["ours"] is None else f"{r['ours'] * f:.4g}"
        out.append(f"{r['case']:<28}{r['measure']:<16}{s:>12}{o:>12}  {unit}")
    return "\n".join(out) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description="Our nonlinear results beside the seed's Tables 3.1-3.2.")
    ap.add_argument("--rtol", type=float, default=1e-5)
    print(format_table(compare(ap.parse_args().rtol)), end="")


if __name__ == "__main__":
    main()
