"""Is the seed's 20 Hz ripple (100 psi at LF2, 45 psi at the HPU) a matter of the oil's bulk modulus?

The seed gives no bulk modulus (ours, 1.207 GPa, is inferred from its Table 3.3), and the 13 m
from the HPU to LF2 put the line's quarter-wave frequency, c / 4L, near the 20 Hz ripple.  This
script runs the Simscape twin of the baseline for 4 s at several bulk moduli and prints the 20 Hz
amplitude at LF2, LF1 and the HPU and the LF2/HPU ratio (the seed's: 100/45 = 2.2).

    python tools/seed_ripple_experiment.py

Measured (session 3): the ratio stays at 1.27-1.30 from 0.8 to 1.8 GPa, so the bulk modulus does
not explain the seed's ripple.

Second experiment (session 4): **LF2's travel.**  The ripple is LF2's flow swing through the
network's impedance, and the seed's LF2 draws 0-12 gpm, 8 gpm on average (sections 3.2.2 and
3.3.1; the RC filter is sized on that 8 gpm).  Ours draws 3.8 gpm on average: with the kp that
gives the seed's 2 cm step its 0.11 s rise (a velocity gain near 20 /s, a 3 Hz position loop),
LF2 follows only 1.16 mm of its 3 mm, 10 Hz command.  The script then raises LF2's and LF1's kp
(ki = kp/1000 s as before) until LF2's mean flow is the seed's 8 gpm and prints the same figures
with the baseline's other measures.

Third experiment (session 4): **the network mode under the ripple.**  `linhydro analyze
seed_simscape_baseline` lists a mode at 19.0 Hz with damping 0.075 (the loadframes' accumulators
against the hardlines' inertance), just under the 20 Hz ripple.  The script scales the two
pressure-side accumulators' volume by 0.7, 1 and 1.4 (the seed's accumulator block and its gas
volume are not published) and prints the ripple at LF2 and the HPU and their ratio.

Measured (session 4): kp 100 /m brings LF2 to the seed's 8 gpm (2.45 mm of travel) and its ripple
to 84 psi (seed 100), but the HPU's to 64 psi (seed 45) and the pressure to 2078-4155 psi (seed
2300-3900); the accumulator volume x0.7 / x1 / x1.4 moves LF2's ripple 24 / 40 / 16 psi and the
LF2/HPU ratio 0.78 / 1.30 / 2.06.  The ripple sits on a lightly damped mode and is as sensitive as
that to what the seed left unpublished.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from scipy.optimize import brentq

from linhydro.lab import load_lab
from nonlinear.check import run_check
from nonlinear.measures import Traces, ripple_amplitude
from nonlinear.model import simulate

PSI = 6894.757293168361


GPM = 6.309019640e-5
LF2_MEAN = 8 * GPM          # section 3.2.2: "the average flow rate required by loadframe 2 ... 8gpm"


def with_kp(lab, kp: float):
    """Both loadframes with position gain kp [1/m] and ki = kp / 1000 s (the twins' ratio)."""
    return lab.replace(loadframes=tuple(replace(lf, kp=kp, ki=kp * 1e-3) for lf in lab.loadframes))


def lf2_figures(lab) -> dict:
    """LF2's mean flow, travel and the 20 Hz ripple before the step (2-4.9 s), and the run's measures."""
    rep, sim = run_check(lab)
    m = (sim.t > 2.0) & (sim.t < 4.9)
    tr = Traces(sim.t, sim.signals)
    return {"mean_flow": float(sim.signals["lf2.flow"][m].mean()),
            "peak_flow": float(sim.signals["lf2.flow"][m].max()),
            "travel": float(np.ptp(sim.signals["lf2.position"][m]) / 2),
            "ripple": {n: ripple_amplitude(tr, f"{n}.pressure", 2.0, 4.9, 20.0) / PSI for n in ("lf2", "hpu")},
            "measures": rep["measures"]}


def _show(label: str, f: dict) -> None:
    me = f["measures"]
    print(f"{label}: LF2 travels {f['travel'] * 1e3:.2f} mm of 3 mm, draws {f['mean_flow'] / GPM:.1f} gpm mean, "
          f"{f['peak_flow'] / GPM:.1f} gpm peak (seed 8, 12); ripple LF2 {f['ripple']['lf2']:.0f} psi, "
          f"HPU {f['ripple']['hpu']:.0f} psi (seed 100, 45); pressure {me['min_pressure'] / PSI:.0f}-"
          f"{me['peak_pressure'] / PSI:.0f} psi (seed 2300-3900); LF2 error {me['tracking_error_min_percent']:+.2f}/"
          f"{me['tracking_error_max_percent']:+.2f} % (seed +-4.5); LF1 peak {me['peak_flow']['lf1'] / GPM:.1f} gpm "
          "(seed 78)")


def main() -> None:
    lab = load_lab("seed_simscape_baseline")
    _show(f"twin, kp {lab.loadframes[0].kp:.1f} /m", lf2_figures(lab))
    kp = brentq(lambda k: lf2_figures(with_kp(lab, k))["mean_flow"] - LF2_MEAN, 40.0, 300.0, xtol=0.5)
    _show(f"kp {kp:.0f} /m (LF2 at the seed's 8 gpm)", lf2_figures(with_kp(lab, kp)))
    for scale in (0.7, 1.0, 1.4):
        accs = tuple(replace(a, volume=a.volume * scale) if a.side != "return" else a for a in lab.accumulators)
        f = lf2_figures(lab.replace(accumulators=accs))
        print(f"pressure-side accumulators x{scale:g} in volume: ripple LF2 {f['ripple']['lf2']:.1f} psi, "
              f"HPU {f['ripple']['hpu']:.1f} psi, LF2/HPU {f['ripple']['lf2'] / f['ripple']['hpu']:.2f} (seed 2.2)")
    for beta in (0.8e9, 1.0e9, 1.207e9, 1.5e9, 1.8e9):
        run = simulate(lab.replace(fluid=replace(lab.fluid, bulk_modulus=beta)), 4.0)
        tr = Traces(run.t, run.signals)
        amp = {n: ripple_amplitude(tr, f"{n}.pressure", 2.0, 4.0, 20.0) / PSI for n in ("lf2", "lf1", "hpu")}
        c4l = math.sqrt(beta / lab.fluid.density) / (4 * 13.0)
        print(f"beta {beta / 1e9:.2f} GPa (c/4L over 13 m: {c4l:.1f} Hz): ripple at 20 Hz "
              + ", ".join(f"{n} {a:.1f} psi" for n, a in amp.items())
              + f"; LF2/HPU {amp['lf2'] / amp['hpu']:.2f} (seed 2.2)")


if __name__ == "__main__":
    main()
