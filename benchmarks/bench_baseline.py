"""Speed of the nonlinear checker on the seed baseline (issue 3's benchmark).

Prints, for the default integrator (Radau IIA compiled end to end with the kernel,
``nonlinear.radau``), for SciPy's LSODA over the same compiled kernel (the default until
session 4), and for a plain ``solve_ivp`` BDF over the same kernel run as plain Python/NumPy:
wall time, per simulated second, steps, RHS evaluations and Jacobians; the one-time compilation
or cache load; and how far the measures at the working tolerance sit from a reference run at
rtol 1e-8.

The baseline's step comes at 5 s, so "5 s of the baseline" is timed as the 5 s around it
(4-9 s: a run to 9 s less a run to 4 s) as well as the first 5 s (the sine alone).

    python benchmarks/bench_baseline.py [--seconds 10] [--plain-seconds 10] [--rtol 1e-5] [--repeat 3]
                                        [--against CHECKOUT]

``--against`` times another checkout of linhydro in the same run, with the same script (a git
worktree of an earlier commit: ``git worktree add /tmp/old COMMIT``): its figures print first,
then this checkout's, so a kernel change is judged side by side on one machine at one time.
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import time
from pathlib import Path

from linhydro.lab import load_lab
from nonlinear.check import run_check
from nonlinear.model import COMPILED_RADAU, simulate

KEYS = ("ripple_amplitude", "peak_pressure", "min_pressure", "tracking_error_min_percent",
        "tracking_error_max_percent", "peak_pump_flow", "settling_time")


def _best(lab, t_end: float, rtol: float, method: str, repeat: int):
    """The fastest of ``repeat`` runs (the machine's timings scatter; the minimum is the cost)."""
    runs = [simulate(lab, t_end, rtol=rtol, method=method) for _ in range(repeat)]
    return min(runs, key=lambda r: r.wall_time)


def rhs_cost(lab, calls: int = 200_000, repeat: int = 5) -> tuple[float, int]:
    """Cost of one evaluation of the compiled kernel [s], in a compiled loop (no Python per call), and the
    state count: the kernel alone, apart from the integrator's steps, Jacobians and LU factors."""
    import numba
    import numpy as np

    from nonlinear.kernel import make_kernel
    from nonlinear.model import build_plant, initial_state

    plant = build_plant(lab)
    rhs, _ = make_kernel(True)
    y = initial_state(plant)
    dy, aux = np.empty_like(y), np.zeros(plant.n_aux)

    @numba.njit
    def loop(n, y, dy, aux, args):
        s = 0.0
        for k in range(n):
            y[0] += 1e-9
            rhs(0.1 + k * 1e-6, y, dy, aux, *args)
            s += dy[0]
        return s

    args = tuple(plant.arrays)
    loop(10, y, dy, aux, args)
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        loop(calls, y, dy, aux, args)
        best = min(best, time.perf_counter() - t0)
    return best / calls, plant.n_states


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--plain-seconds", type=float, default=10.0)
    ap.add_argument("--rtol", type=float, default=1e-5)
    ap.add_argument("--repeat", type=int, default=3, help="runs per figure; the fastest is printed")
    ap.add_argument("--against", type=Path, help="another linhydro checkout, timed first in the same run")
    a = ap.parse_args()
    if a.against is not None:
        old = a.against.resolve()
        if not (old / "nonlinear" / "kernel.py").is_file():
            sys.exit(f"bench_baseline: --against {old}: not a linhydro checkout (no nonlinear/kernel.py there).")
        args = [sys.executable, str(Path(__file__).resolve()), "--seconds", str(a.seconds), "--plain-seconds",
                str(a.plain_seconds), "--rtol", str(a.rtol), "--repeat", str(a.repeat)]
        print(f"== {old} ==", flush=True)
        subprocess.run(args, cwd=old, env={**os.environ, "PYTHONPATH": str(old)}, check=True)
        print(f"== {Path(__file__).resolve().parents[1]} (this checkout) ==", flush=True)
    lab = load_lab("seed_baseline")
    t0 = time.perf_counter()
    simulate(lab, 0.01)
    print(f"first call (numba compile or cache load + 0.01 s run): {time.perf_counter() - t0:.2f} s")
    cost, n = rhs_cost(lab)
    print(f"one RHS evaluation of the compiled kernel: {cost * 1e6:.3f} us ({n} states; a compiled loop of 200k calls)")
    for method, label in ((COMPILED_RADAU, "compiled kernel + compiled Radau IIA (default)"),
                          ("LSODA", "compiled kernel + SciPy LSODA")):
        r = _best(lab, a.seconds, a.rtol, method, a.repeat)
        print(f"{label}, rtol {a.rtol:g}: {r.wall_time:.3f} s for {a.seconds:g} s simulated "
              f"= {r.wall_time / a.seconds:.4f} s per simulated second; {r.nfev} RHS, {r.njev} Jacobians"
              + (f", {r.nsteps} steps" if r.nsteps else ""))
        w9, w4 = (_best(lab, t, a.rtol, method, a.repeat).wall_time for t in (9.0, 4.0))
        w5 = _best(lab, 5.0, a.rtol, method, a.repeat).wall_time
        print(f"  5 s of the baseline: {w9 - w4:.3f} s wall for 4-9 s (the step at 5 s), {w5:.3f} s for 0-5 s "
              "(the sine alone); the seed's Simscape: 45.26 s at rtol 1e-5")
    if a.plain_seconds > 0:
        rp = simulate(lab, a.plain_seconds, rtol=a.rtol, method="BDF", compiled=False, max_wall=3600)
        print(f"plain Python/NumPy kernel, solve_ivp BDF, rtol {a.rtol:g}: {rp.wall_time:.2f} s for "
              f"{a.plain_seconds:g} s = {rp.wall_time / a.plain_seconds:.3f} s per simulated second; "
              f"{rp.nfev} RHS, {rp.njev} Jacobians")
    ref, _ = run_check(lab, rtol=1e-8, method="LSODA")
    got, _ = run_check(lab, rtol=a.rtol)
    worst = 0.0
    for k in KEYS:
        x, y = got["measures"][k], ref["measures"][k]
        rel = abs(x - y) / abs(y)
        worst = max(worst, rel)
        print(f"  {k:<28} rtol {a.rtol:g}: {x:.6g}   LSODA rtol 1e-8: {y:.6g}   rel. diff {100 * rel:.3f} %")
    print(f"worst measure difference against the rtol 1e-8 reference: {100 * worst:.3f} % (target < 0.5 %)")
    print(f"reference run (LSODA, rtol 1e-8): {ref['solver']['wall_time_s']:.2f} s wall")


if __name__ == "__main__":
    main()
