"""What the seed's own valve area would do: the baseline with a 3.56e-4 m^2 servovalve.

Table 2.1 gives the servovalve a maximum area of 3.56e-4 m^2 -- 20-28 times what its 15 gpm at
1000 psi rating implies (see the audit) -- and section 2.3 reports LF1 drawing 78 gpm, which
only such a valve can pass.  This script runs the baseline with that area (a land of 3.56e-4 m^2
at Cd 0.6 passes about 300 gpm at 500 psi) for a few position gains, to show how much of the
gap between our baseline and the seed's comes from the valve.

    python tools/seed_valve_experiment.py
"""

from __future__ import annotations

import math
from dataclasses import replace

from linhydro.lab import load_lab
from nonlinear.check import run_check

PSI = 6894.757293168361


def main() -> None:
    lab = load_lab("seed_baseline")
    area, cd, rho = 3.56e-4, 0.6, lab.fluid.density
    lf0 = lab.loadframes[0]
    q_r = cd * area * math.sqrt(2 * (lf0.valve_rated_pressure_drop / 2) / rho)
    print(f"valve of 3.56e-4 m^2 per land: rated flow {q_r * 15850.32:.0f} gpm at 1000 psi")
    for kp in (88.0, 10.0, 4.4):
        lfs = tuple(replace(lf, valve_rated_flow=q_r, kp=kp, ki=kp * 1e-3) for lf in lab.loadframes)
        rep, _ = run_check(lab.replace(loadframes=lfs))
        m = rep["measures"]
        print(f"kp {kp:5.1f} /m: LF1 peak {m['peak_flow']['lf1'] * 15850.32:5.0f} gpm, pressure "
              f"{m['min_pressure'] / PSI:5.0f}-{m['peak_pressure'] / PSI:5.0f} psi, ripple at LF2 "
              f"{m['ripple_amplitude'] / PSI:4.0f} psi, LF2 error {m['tracking_error_min_percent']:+.1f}/"
              f"{m['tracking_error_max_percent']:+.1f} %  (seed: 78 gpm, 2300-3900 psi, 100 psi, -4.5/+4.5 %)")


if __name__ == "__main__":
    main()
