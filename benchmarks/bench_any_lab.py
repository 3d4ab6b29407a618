"""Simulation cost of a lab written from datasheets beside the seed baseline's, per state (issue 17).

Prints, for ``seed_baseline`` and ``benchmarks/labs/datasheet_two_frames.toml`` (two frames on one
pump, 15 m + 3 m of hardline, 1 L accumulators, P-only loops at kp 220 /m, null opening 1e-4):

- the state count, the fastest of ``--repeat`` runs of 5 s simulated (compiled Radau, rtol 1e-5),
  its steps, RHS evaluations and Jacobians;
- the cost per state and simulated second, and the datasheet lab's ratio to the seed's (target <= 3);
- every check measure of the datasheet lab against an LSODA rtol 1e-8 reference (target < 0.5 %).

A Hopsan-class fixed-step figure is printed beside them when a ``hopsancli`` is on the PATH
(skipped otherwise: it needs a Hopsan model of the lab, which is not shipped).

Run: ``python benchmarks/bench_any_lab.py`` (about a minute; the reference run is most of it).
"""

from __future__ import annotations

import argparse
import shutil
import time
from pathlib import Path

from linhydro.lab import load_lab
from nonlinear.check import run_check
from nonlinear.model import simulate

HERE = Path(__file__).resolve().parent
DATASHEET = HERE / "labs" / "datasheet_two_frames.toml"
KEYS = ("ripple_amplitude", "peak_pressure", "min_pressure", "tracking_error_min_percent",
        "tracking_error_max_percent", "peak_pump_flow", "settling_time")


def _cost(lab, t_end: float, repeat: int):
    """The fastest of ``repeat`` runs of ``t_end`` seconds (timings scatter; the minimum is the cost)."""
    simulate(lab, 0.01)                               # compile or load the cache first
    return min((simulate(lab, t_end) for _ in range(repeat)), key=lambda r: r.wall_time)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=5.0, help="simulated time per run [s]")
    ap.add_argument("--repeat", type=int, default=3, help="runs per figure; the fastest is printed")
    ap.add_argument("--no-reference", action="store_true", help="skip the rtol 1e-8 accuracy check")
    a = ap.parse_args()
    per_state = {}
    for name, src in (("seed_baseline", "seed_baseline"), ("datasheet_two_frames", str(DATASHEET))):
        lab = load_lab(src)
        r = _cost(lab, a.seconds, a.repeat)
        n = r.plant.n_states
        per_state[name] = r.wall_time / a.seconds / n
        print(f"{name}: {n} states, {r.wall_time:.3f} s wall for {a.seconds:g} s simulated; {r.nsteps} steps, "
              f"{r.nfev} RHS, {r.njev} Jacobians; {1e6 * per_state[name]:.1f} us per state per simulated second")
    ratio = per_state["datasheet_two_frames"] / per_state["seed_baseline"]
    print(f"datasheet lab / seed baseline, per state: {ratio:.2f}x (target <= 3x)")
    if not a.no_reference:
        lab = load_lab(str(DATASHEET))
        t0 = time.perf_counter()
        ref, _ = run_check(lab, rtol=1e-8, method="LSODA")
        wall = time.perf_counter() - t0
        got, _ = run_check(lab)
        worst = 0.0
        for k in KEYS:
            x, y = got["measures"][k], ref["measures"][k]
            rel = abs(x - y) / abs(y) if y else abs(x)
            worst = max(worst, rel)
            print(f"  {k:<28} {x:.6g}   LSODA rtol 1e-8: {y:.6g}   rel. diff {100 * rel:.4f} %")
        print(f"worst measure difference against the reference: {100 * worst:.4f} % (target < 0.5 %); "
              f"the reference took {wall:.1f} s")
    if shutil.which("hopsancli") is None:
        print("hopsancli not on the PATH: no Hopsan fixed-step figure (skipped)")
    else:
        print("hopsancli found, but no Hopsan model of the datasheet lab is shipped: not run")


if __name__ == "__main__":
    main()
