"""The whole calibration loop on 10 s of data from the seed's baseline lab (issue 5's benchmark).

Synthetic data with a hidden gas precharge at LF2 (1400 psi against the lab file's 1000 psi),
then: a fit of the parameter the user names (none here: the loop starts from the lab file),
the effect library's full set of candidates ranked, the best fitted, accepted on BIC -- as
``linhydro calibrate --trace`` runs it.  Prints the wall time against the 2-minute target.

    python benchmarks/bench_loop.py [--seconds 10] [--sensors]

``--sensors`` adds the opt-in transducer lags and delays (``linhydro calibrate --sensors``).
"""

from __future__ import annotations

import argparse
import time

from linhydro.lab import load_lab
from nonlinear.calibration.effects import LIBRARY, SENSOR_EFFECTS, candidates, trace
from nonlinear.calibration.synth import synthesize

SIGNALS = ["hpu.pressure", "lf1.pressure", "lf2.pressure", "lf1.position", "lf2.position", "lf1.command",
           "lf2.command"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--sensors", action="store_true", help="also the transducers' lags and delays")
    a = ap.parse_args()
    library = LIBRARY + SENSOR_EFFECTS if a.sensors else LIBRARY
    lab = load_lab("seed_baseline")
    t0 = time.perf_counter()
    meas = synthesize(lab, {"accumulator.acc_lf2.precharge": 1400 * 6894.757}, SIGNALS, a.seconds)
    t1 = time.perf_counter()
    res = trace(lab, meas, library=library)
    t2 = time.perf_counter()
    print(f"data: {a.seconds:g} s at {meas.sample_rate:g} Hz, {len(SIGNALS)} signals "
          f"({t1 - t0:.1f} s to synthesise)")
    print(f"library: {len(candidates(lab, library, SIGNALS))} placed candidates (sensor offsets at the "
          f"{sum(not s.endswith('.command') for s in SIGNALS)} measured signals included)")
    for r in res.accepted:
        lo, hi = r["ci95"]
        print(f"accepted: {r['effect']} at {r['path']} = {r['value']:.5g} (95 % {lo:.4g} .. {hi:.4g})")
    print(f"rounds: {len(res.rounds)}; unexplained: {sorted(res.unexplained) if res.unexplained else 'none'}")
    print(f"simulations: {res.simulations} ({(t2 - t1) / max(res.simulations, 1):.3f} s wall each on average)")
    for w in res.warnings:
        print(f"warning: {w}")
    print(f"loop wall time: {t2 - t1:.1f} s (target < 120 s)")


if __name__ == "__main__":
    main()
