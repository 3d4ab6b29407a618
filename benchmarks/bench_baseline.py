"""Speed of the nonlinear checker on the seed baseline (issue 3's benchmark).

Prints, for the compiled kernel with LSODA and for a plain solve_ivp BDF over the same kernel run
as plain Python/NumPy: wall time per simulated second, RHS evaluations and Jacobians; the
one-time compilation; and how far the measures at the working tolerance sit from a reference
run at rtol 1e-8.

    python benchmarks/bench_baseline.py [--seconds 10] [--plain-seconds 10] [--rtol 1e-5]
"""

from __future__ import annotations

import argparse
import time

from linhydro.lab import load_lab
from nonlinear.check import run_check
from nonlinear.model import simulate

KEYS = ("ripple_amplitude", "peak_pressure", "min_pressure", "tracking_error_min_percent",
        "tracking_error_max_percent", "peak_pump_flow")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--plain-seconds", type=float, default=10.0)
    ap.add_argument("--rtol", type=float, default=1e-5)
    a = ap.parse_args()
    lab = load_lab("seed_baseline")
    t0 = time.perf_counter()
    simulate(lab, 0.01)
    print(f"first call (numba compile or cache load + 0.01 s run): {time.perf_counter() - t0:.2f} s")
    r = simulate(lab, a.seconds, rtol=a.rtol)
    print(f"compiled kernel, LSODA, rtol {a.rtol:g}: {r.wall_time:.3f} s for {a.seconds:g} s simulated "
          f"= {r.wall_time / a.seconds:.3f} s per simulated second; {r.nfev} RHS, {r.njev} Jacobians")
    r5 = simulate(lab, 5.0, rtol=a.rtol)
    print(f"  5 s of the baseline: {r5.wall_time:.3f} s wall (seed's Simscape: 45.26 s at rtol 1e-5)")
    if a.plain_seconds > 0:
        rp = simulate(lab, a.plain_seconds, rtol=a.rtol, method="BDF", compiled=False, max_wall=3600)
        print(f"plain Python/NumPy kernel, solve_ivp BDF, rtol {a.rtol:g}: {rp.wall_time:.2f} s for "
              f"{a.plain_seconds:g} s = {rp.wall_time / a.plain_seconds:.3f} s per simulated second; "
              f"{rp.nfev} RHS, {rp.njev} Jacobians")
    ref, _ = run_check(lab, rtol=1e-8)
    got, _ = run_check(lab, rtol=a.rtol)
    worst = 0.0
    for k in KEYS:
        x, y = got["measures"][k], ref["measures"][k]
        rel = abs(x - y) / abs(y)
        worst = max(worst, rel)
        print(f"  {k:<28} rtol {a.rtol:g}: {x:.6g}   rtol 1e-8: {y:.6g}   rel. diff {100 * rel:.3f} %")
    print(f"worst measure difference against rtol 1e-8: {100 * worst:.3f} % (target < 0.5 %)")
    print(f"reference run at rtol 1e-8: {ref['solver']['wall_time_s']:.2f} s wall")


if __name__ == "__main__":
    main()
