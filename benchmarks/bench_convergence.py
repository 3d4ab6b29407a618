"""Convergence study like the seed's Appendix B: the measures of the baseline at rtol 1e-3 ... 1e-8.

    python benchmarks/bench_convergence.py
"""

from __future__ import annotations

from linhydro.lab import load_lab
from nonlinear.check import run_check

KEYS = ("ripple_amplitude", "peak_pressure", "min_pressure", "tracking_error_min_percent",
        "tracking_error_max_percent", "settling_time")


def main() -> None:
    lab = load_lab("seed_baseline")
    run_check(lab, rtol=1e-3)  # compile / load the cache first
    print(f"{'rtol':>8} {'wall [s]':>9} " + " ".join(f"{k[:18]:>19}" for k in KEYS))
    for rtol in (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8):
        rep, _ = run_check(lab, rtol=rtol)
        m = rep["measures"]
        vals = " ".join(f"{m[k]:>19.6g}" for k in KEYS)
        print(f"{rtol:>8.0e} {rep['solver']['wall_time_s']:>9.2f} {vals}")


if __name__ == "__main__":
    main()
