"""What replaying a run's steps buys a fit: integration error, steps and Jacobian accuracy by tolerance.

On ``benchmarks/labs/outside_two_frames.toml`` (two frames written from datasheets, 111 states),
``--seconds`` of its commands (default 2.5 s): for each (rtol, atol_scale) the steps and wall time
of one run, the outputs' error against a run at rtol 1e-10, and a forward difference of the
frameB pressure in acc_b's precharge (a step of 1e-3 in log10, as a fit takes) against the same
difference at rtol 1e-10 -- between two adaptive runs, and between two runs replayed on the first
one's steps (``nonlinear.model.simulate(grid=...)``).  The fit's tolerances
(:data:`nonlinear.calibration.fit.FIT_RTOL`) were chosen on these figures.

    python benchmarks/bench_replay.py [--seconds 2.5]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from linhydro.lab import load_lab
from nonlinear.calibration.paths import get_param, with_params
from nonlinear.model import simulate

LAB = Path(__file__).resolve().parent / "labs" / "outside_two_frames.toml"
PATH = "accumulator.acc_b.precharge"
SIGNALS = ("hpu.pressure", "frameA.pressure", "frameB.pressure")
SETTINGS = ((1e-6, 1e-3), (1e-5, 1e-3), (1e-5, 1.0), (1e-4, 1.0))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=2.5)
    a = ap.parse_args()
    lab = load_lab(LAB)
    p0 = get_param(lab, PATH)
    dp = p0 * (10 ** 1e-3 - 1)
    lab1 = with_params(lab, {PATH: p0 + dp})
    simulate(lab, 0.05)         # compile
    ref0 = simulate(lab, a.seconds, rtol=1e-10, atol_scale=1e-3)
    ref1 = simulate(lab1, a.seconds, rtol=1e-10, atol_scale=1e-3)
    d_ref = (ref1.signals["frameB.pressure"] - ref0.signals["frameB.pressure"]) / dp

    def off(d: np.ndarray) -> float:
        return float(np.linalg.norm(d - d_ref) / np.linalg.norm(d_ref))

    print(f"{lab.name}, {a.seconds:g} s; reference rtol 1e-10: {ref0.nsteps} steps")
    for rtol, atol_scale in SETTINGS:
        t0 = time.perf_counter()
        base = simulate(lab, a.seconds, rtol=rtol, atol_scale=atol_scale, record=True)
        wall = time.perf_counter() - t0
        moved = simulate(lab1, a.seconds, rtol=rtol, atol_scale=atol_scale)
        t0 = time.perf_counter()
        r0 = simulate(lab, a.seconds, rtol=rtol, atol_scale=atol_scale, grid=base.grid)
        wall_replay = time.perf_counter() - t0
        r1 = simulate(lab1, a.seconds, rtol=rtol, atol_scale=atol_scale, grid=base.grid)
        errors = ", ".join(f"{s} {np.sqrt(np.mean((base.signals[s] - ref0.signals[s]) ** 2)):.2g} Pa rms "
                           f"({np.max(np.abs(base.signals[s] - ref0.signals[s])):.2g} max)" for s in SIGNALS)
        sig = "frameB.pressure"
        adaptive = off((moved.signals[sig] - base.signals[sig]) / dp)
        replayed = off((r1.signals[sig] - r0.signals[sig]) / dp)
        print(f"rtol {rtol:g}, atol_scale {atol_scale:g}: {base.nsteps} steps, {wall:.2f} s (replayed "
              f"{wall_replay:.2f} s); error {errors}; the difference off by {adaptive:.2g} between adaptive runs, "
              f"{replayed:.2g} replayed")


if __name__ == "__main__":
    main()
