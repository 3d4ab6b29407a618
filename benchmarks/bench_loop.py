"""The whole calibration loop on 10 s of synthetic data (issue 5's benchmark; issue 16's on a lab not the seed's).

``--lab seed`` (the default): the seed's baseline, 500 Hz, a hidden gas precharge at LF2 (1400 psi
against the lab file's 1000 psi).  ``--lab datasheet``: ``benchmarks/labs/datasheet_two_frames.toml``
(two frames written from datasheets), 2 kHz, a hidden precharge at frameB's accumulator (1800 psi
against 1500 psi).  Seven signals either way (three pressures, two positions, two commands), then:
a fit of the parameter the user names (none here: the loop starts from the lab file), the effect
library's full set of candidates ranked, the best fitted, accepted on BIC -- as
``linhydro calibrate --trace`` runs it.  Prints the wall time against the 2-minute target.

    python benchmarks/bench_loop.py [--lab seed|datasheet] [--seconds 10] [--sensors]

``--sensors`` adds the opt-in transducer lags and delays (``linhydro calibrate --sensors``).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from linhydro.lab import load_lab
from nonlinear.calibration.effects import LIBRARY, SENSOR_EFFECTS, candidates, trace
from nonlinear.calibration.synth import synthesize

PSI = 6894.757
#: per lab: where it is, its signals, the hidden change, the sample rate [Hz]
CASES = {
    "seed": ("seed_baseline", ["hpu.pressure", "lf1.pressure", "lf2.pressure", "lf1.position", "lf2.position",
                               "lf1.command", "lf2.command"], {"accumulator.acc_lf2.precharge": 1400 * PSI}, 500.0),
    "datasheet": (str(Path(__file__).resolve().parent / "labs" / "datasheet_two_frames.toml"),
                  ["hpu.pressure", "frameA.pressure", "frameB.pressure", "frameA.position", "frameB.position",
                   "frameA.command", "frameB.command"], {"accumulator.acc_b.precharge": 1800 * PSI}, 2000.0),
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--sensors", action="store_true", help="also the transducers' lags and delays")
    ap.add_argument("--lab", choices=sorted(CASES), default="seed", help="which lab's data (module docstring)")
    a = ap.parse_args()
    library = LIBRARY + SENSOR_EFFECTS if a.sensors else LIBRARY
    src, signals, hidden, rate = CASES[a.lab]
    lab = load_lab(src)
    t0 = time.perf_counter()
    meas = synthesize(lab, hidden, signals, a.seconds, rate=rate)
    t1 = time.perf_counter()
    res = trace(lab, meas, library=library)
    t2 = time.perf_counter()
    print(f"data: {lab.name}, {a.seconds:g} s at {meas.sample_rate:g} Hz, {len(signals)} signals "
          f"({t1 - t0:.1f} s to synthesise); hidden: "
          + ", ".join(f"{k} = {v / PSI:.0f} psi" for k, v in hidden.items()))
    print(f"library: {len(candidates(lab, library, signals))} placed candidates (sensor offsets at the "
          f"{sum(not s.endswith('.command') for s in signals)} measured signals included)")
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
