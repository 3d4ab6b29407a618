"""Is the seed's 20 Hz ripple (100 psi at LF2, 45 psi at the HPU) a matter of the oil's bulk modulus?

The seed gives no bulk modulus (ours, 1.207 GPa, is inferred from its Table 3.3), and the 13 m
from the HPU to LF2 put the line's quarter-wave frequency, c / 4L, near the 20 Hz ripple.  This
script runs the Simscape twin of the baseline for 4 s at several bulk moduli and prints the 20 Hz
amplitude at LF2, LF1 and the HPU and the LF2/HPU ratio (the seed's: 100/45 = 2.2).

    python tools/seed_ripple_experiment.py

Measured (session 3): the ratio stays at 1.27-1.30 from 0.8 to 1.8 GPa, so the bulk modulus does
not explain the seed's ripple.
"""

from __future__ import annotations

import math
from dataclasses import replace

from linhydro.lab import load_lab
from nonlinear.measures import Traces, ripple_amplitude
from nonlinear.model import simulate

PSI = 6894.757293168361


def main() -> None:
    lab = load_lab("seed_simscape_baseline")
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
