"""Calibrate the loadframe position gain the seed left without units (Table 2.4).

The seed tuned its loadframe so that a 2 cm step on the single-loadframe rig (Table 2.3) rose
(10-90 %) in 0.11 s and settled (2 %) in 0.13 s (section 2.2.2.4.4).  This script runs that rig in
the nonlinear checker for a range of kp (ki = kp / 1000 s, the seed's I/P ratio) and picks the kp
that minimises the summed squared relative errors of the two times.  Nothing else is fitted.

    python tools/calibrate_seed_gains.py [--valve-flow "42 gpm"]

``--valve-flow`` runs the rig with another servovalve rating (the seed_simscape_* examples'
valve, calibrated by ``tools/calibrate_seed_simscape.py``); the default is the lab's 15 gpm.
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np
from scipy.optimize import minimize_scalar

from linhydro.lab import load_lab
from linhydro.units import to_si
from nonlinear.measures import Traces, rise_time, settling_time
from nonlinear.model import simulate

RISE, SETTLE = 0.11, 0.13


def times(kp: float, valve_flow: float | None = None) -> tuple[float, float]:
    """(rise, settling) of the 2 cm step for a position gain kp [1/m] (and a valve rating [m^3/s])."""
    lab = load_lab("seed_tuning_rig")
    lf = replace(lab.loadframes[0], kp=kp, ki=kp * 1e-3)
    if valve_flow is not None:
        lf = replace(lf, valve_rated_flow=valve_flow)
    r = simulate(lab.replace(loadframes=(lf,)), 2.0, rtol=1e-6)
    tr = Traces(r.t, r.signals)
    return rise_time(tr, "lf1.position", 1.0, 0.02), settling_time(tr, "lf1.position", 1.0, 0.02)


def cost(kp: float, valve_flow: float | None = None) -> float:
    """Summed squared relative errors against the seed's 0.11 s and 0.13 s."""
    rt, st = times(kp, valve_flow)
    return (rt / RISE - 1) ** 2 + (st / SETTLE - 1) ** 2


def best_kp(valve_flow: float | None = None, bounds: tuple[float, float] = (50.0, 130.0)) -> float:
    """The kp [1/m] that best meets the seed's rise and settling times (bounded scalar search)."""
    res = minimize_scalar(cost, bounds=bounds, method="bounded", args=(valve_flow,), options={"xatol": 0.5})
    return float(res.x)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--valve-flow", help='servovalve rated flow, e.g. "42 gpm" (default: the lab\'s)')
    args = ap.parse_args()
    q = to_si(args.valve_flow, "m^3/s", "--valve-flow") if args.valve_flow else None
    # kp times the valve's flow gain is what the small-signal loop sees: scan about 88 /m at 15 gpm
    scale = 1.0 if q is None else 15 / (q * 15850.32)
    lo, hi = 50 * scale, 130 * scale
    for kp in np.linspace(lo, hi, 9):
        rt, st = times(kp, q)
        print(f"kp {kp:6.1f} /m: rise {rt:.4f} s, settling {st:.4f} s, cost {cost(kp, q):.4f}")
    kp = best_kp(q, (lo, hi))
    rt, st = times(kp, q)
    print(f"best kp = {kp:.1f} /m: rise {rt:.4f} s (seed 0.11), settling {st:.4f} s (seed 0.13)")


if __name__ == "__main__":
    main()
