"""Robust design on the seed baseline: wall time and each candidate's probability of success.

Runs, as a user would::

    linhydro design seed_baseline --target "lf2 error < 1 %" --scenario baseline \\
        --scenario benchmarks/labs/seed_lf1_ramp.toml --spread --uncertain benchmarks/labs/seed_spread.toml \\
        --samples N --json

(bulk modulus 1.0-1.4 GPa, every precharge -20..0 %, two scenarios) and prints the wall time, the
nonlinear runs it made and, per nominally passing candidate, its cost, P(success) and Wilson 95 %
interval and worst draw.

Run: ``python benchmarks/bench_robust.py [--samples 16]``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=16)
    ap.add_argument("--confirm", type=int, default=6)
    a = ap.parse_args()
    cmd = [sys.executable, "-m", "linhydro.cli", "design", "seed_baseline", "--target", "lf2 error < 1 %",
           "--scenario", "baseline", "--scenario", str(HERE / "labs" / "seed_lf1_ramp.toml"), "--spread",
           "--uncertain", str(HERE / "labs" / "seed_spread.toml"), "--samples", str(a.samples),
           "--confirm", str(a.confirm), "--json"]
    t0 = time.perf_counter()
    run = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if run.returncode not in (0, 1):
        sys.exit(f"bench_robust: design failed (exit {run.returncode}):\n{run.stderr}")
    rb = json.loads(run.stdout)["robust"]
    n_c = len(rb["candidates"])
    print(f"design --spread, {a.samples} draws x 2 scenarios x {n_c} nominally passing candidates "
          f"({2 * a.samples * n_c} robust runs after the search): {wall:.1f} s wall")
    for c in rb["candidates"]:
        print(f"  ${c['cost']:>5.0f}  {c['design']}: P = {c['probability']:.2f} ({c['passed']}/{c['samples']}; "
              f"95 % {c['ci95'][0]:.2f}-{c['ci95'][1]:.2f}), worst draw {c['worst']['measure']:.3g} %")
    best = rb["best"]
    print("cheapest robust design: " + (f"{best['design']} (${best['cost']:.0f}, P = {best['probability']:.2f})"
                                        if best else "none"))


if __name__ == "__main__":
    main()
