"""Calibrate the loadframe position gain the seed left without units (Table 2.4).

The seed tuned its loadframe so that a 2 cm step on the single-loadframe rig (Table 2.3) rose
(10-90 %) in 0.11 s and settled (2 %) in 0.13 s (section 2.2.2.4.4).  This script runs that rig in
the nonlinear checker for a range of kp (ki = kp / 1000 s, the seed's I/P ratio) and picks the kp
that minimises the summed squared relative errors of the two times.  Nothing else is fitted.

    python tools/calibrate_seed_gains.py
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from scipy.optimize import minimize_scalar

from linhydro.lab import load_lab
from nonlinear.measures import Traces, rise_time, settling_time
from nonlinear.model import simulate

RISE, SETTLE = 0.11, 0.13


def times(kp: float) -> tuple[float, float]:
    """(rise, settling) of the 2 cm step for a position gain kp [1/m]."""
    lab = load_lab("seed_tuning_rig")
    lf = replace(lab.loadframes[0], kp=kp, ki=kp * 1e-3)
    r = simulate(lab.replace(loadframes=(lf,)), 2.0, rtol=1e-6)
    tr = Traces(r.t, r.signals)
    return rise_time(tr, "lf1.position", 1.0, 0.02), settling_time(tr, "lf1.position", 1.0, 0.02)


def cost(kp: float) -> float:
    """Summed squared relative errors against the seed's 0.11 s and 0.13 s."""
    rt, st = times(kp)
    return (rt / RISE - 1) ** 2 + (st / SETTLE - 1) ** 2


def main() -> None:
    for kp in np.linspace(50, 130, 9):
        rt, st = times(kp)
        print(f"kp {kp:6.1f} /m: rise {rt:.4f} s, settling {st:.4f} s, cost {cost(kp):.4f}")
    best = minimize_scalar(cost, bounds=(50, 130), method="bounded", options={"xatol": 0.5})
    rt, st = times(best.x)
    print(f"best kp = {best.x:.1f} /m: rise {rt:.4f} s (seed 0.11), settling {st:.4f} s (seed 0.13)")


if __name__ == "__main__":
    main()
