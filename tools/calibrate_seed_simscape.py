"""Calibrate the two things the seed's Simscape model left open, so its baseline can be reproduced.

The built-in ``seed_*`` examples use the physically consistent values (a 15 gpm servovalve, as
Table 2.1 rates it, and a pump compensator that does not wind up).  With them our baseline is
milder than the seed's (2706-3291 psi and +-1.4 % against 2300-3900 psi and +-4.5 %).  Two of the
seed model's settings are not published, and its own results pin them:

1. **The servovalve's flow.**  Table 2.1 rates the valve at 15 gpm at 1000 psi *and* gives it a
   3.56e-4 m^2 area (which passes about 450 gpm); section 2.3 reports LF1 drawing a 78 gpm peak,
   which neither passes.  The rated flow is chosen so that LF1's peak in the baseline is 78 gpm.
2. **The pump PID's anti-wind-up.**  The seed does not name one; Simulink's PID block has none by
   default, and the seed's description of the pump (section 2.3: held at 30 gpm until 5.5 s, then
   at 0 gpm, rising again only at 7.25 s, Fig. 3.11) is a wound-up integrator's.  So the
   ``seed_simscape_*`` examples set ``anti_windup_time = "0 s"``.

With the valve changed, kp is calibrated again on the tuning rig exactly as before
(``tools/calibrate_seed_gains.py --valve-flow``): the loop gain kp * Kq is what the 2 cm step sees.

    python tools/calibrate_seed_simscape.py

prints the rated flow and the kp that ``tools/make_seed_examples.py`` writes into the
``seed_simscape_*`` examples.
"""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

from scipy.optimize import brentq

from linhydro.lab import load_lab
from nonlinear.check import run_check

sys.path.insert(0, str(Path(__file__).resolve().parent))
from calibrate_seed_gains import best_kp, times  # noqa: E402

GPM = 6.309019640e-5
LF1_PEAK = 78 * GPM          # section 2.3: "a peak value of 4.8e-3 m^3/s (78gpm)"


def lf1_peak(valve_flow: float) -> float:
    """LF1's peak supply flow [m^3/s] in the baseline with a valve of this rating, kp holding kp * Kq."""
    lab = load_lab("seed_baseline")
    pump = replace(lab.pump, anti_windup_time=0.0)
    lfs = tuple(replace(lf, valve_rated_flow=valve_flow, kp=lf.kp * lf.valve_rated_flow / valve_flow,
                        ki=lf.ki * lf.valve_rated_flow / valve_flow) for lf in lab.loadframes)
    rep, _ = run_check(lab.replace(pump=pump, loadframes=lfs))
    return rep["measures"]["peak_flow"]["lf1"]


def main() -> None:
    q = brentq(lambda qr: lf1_peak(qr) - LF1_PEAK, 20 * GPM, 80 * GPM, xtol=0.05 * GPM)
    print(f"valve rated flow {q / GPM:.1f} gpm at 1000 psi gives LF1 a peak of {lf1_peak(q) / GPM:.1f} gpm "
          "(seed 78 gpm)")
    kp = best_kp(q, (10.0, 80.0))
    rt, st = times(kp, q)
    print(f"kp = {kp:.1f} /m on the tuning rig: rise {rt:.4f} s (seed 0.11), settling {st:.4f} s (seed 0.13)")


if __name__ == "__main__":
    main()
