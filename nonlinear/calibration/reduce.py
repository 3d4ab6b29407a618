"""The loop's model without the released air, where the measured signals cannot tell it is gone.

The nonlinear model releases air from the oil wherever a node's gauge pressure falls below zero
(:func:`linhydro.fluid.release_compliance`, ``fluid.air_release_fraction``).  Near atmospheric
pressure that gas is far more compliant than the oil: on ``benchmarks/labs/outside_two_frames.toml``
frameB's return line swings to -0.25 bar each 5 Hz cycle, where the released air's compliance is 12
times the oil's, and the integrator's Newton iteration fails on a third of its steps there.  One
10 s simulation of that lab (``simulate_run``, measured session 15) takes:

=====================  ==============================  ==============================
released air           rtol 1e-4                        rtol 1e-5
=====================  ==============================  ==============================
0.001 (the default)    0.94 s, 5840 steps, 3486 J      2.41 s, 22032 steps, 8991 J
none                   0.16 s, 2070 steps, 36 J        0.27 s, 4957 steps, 44 J
=====================  ==============================  ==============================

while the signals its recording holds differ little between the two (both at rtol 1e-5): the
supply pressure by 160 Pa rms, the frame pressures by 1-2 Pa, the positions by 7-40 nm, against
0.17-0.18 bar and 2-20 um of measurement noise -- at most 0.9 % of a signal's noise.  The return
line's sub-atmospheric swing is not in the data.  So the calibration loop, whose every simulation is a fit's,
asks first whether the data can see the released air at all: it simulates the lab once without it
and compares each fitted signal's change with that signal's measurement noise
(:func:`nonlinear.calibration.fit.noise_level`).  Where every change is below :data:`REDUCE_SHARE`
of the noise, the loop ranks, screens and confirms on the lab without released air, and the
answer -- the final joint fit, its values and intervals -- is taken on the lab as its file says,
released air and all (:func:`nonlinear.calibration.effects.trace`).  The change is checked again at
the fitted values; where it has grown past the share there, the loop says so.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from linhydro.lab import Lab
from nonlinear.calibration.data import Measurements
from nonlinear.calibration.fit import noise_level, simulate_like
from nonlinear.calibration.paths import get_param, with_params

__all__ = ["REDUCE_SHARE", "AIR_PATH", "air_change", "without_released_air"]

#: the released air is left out of the loop's search where it changes every fitted signal by less
#: than this share of the signal's measurement noise (rms over the record): a twentieth of the noise
#: moves a least-squares cost by a four-hundredth of the noise's own share, far below what ranks
#: two candidates (the outside recording: 0.001 of the noise)
REDUCE_SHARE = 0.05
AIR_PATH = "fluid.air_release_fraction"


def air_change(meas: Measurements, full: dict[str, np.ndarray], reduced: dict[str, np.ndarray],
               names: list[str]) -> dict[str, float]:
    """Each fitted signal's rms change between the model with and without released air, as a share
    of its measurement noise (``noise_level``; a signal without measurable noise: its spread's 1e-3)."""
    out = {}
    for n in names:
        noise = noise_level(meas.signals[n]) or 1e-3 * (float(np.std(meas.signals[n])) or 1.0)
        out[n] = float(np.sqrt(np.mean((np.asarray(full[n]) - np.asarray(reduced[n])) ** 2))) / noise
    return out


def without_released_air(lab: Lab, meas: Measurements, full: dict[str, np.ndarray], names: list[str]
                         ) -> tuple[Lab, dict[str, np.ndarray], dict[str, Any]] | None:
    """The lab without released air, its outputs, and the check whether the data can tell it is gone
    (module docstring); None where the lab has no released air.

    ``full`` is the lab's own outputs (:func:`nonlinear.calibration.fit.simulate_like`).  One
    simulation, at the fit's tolerance.  The check: ``{"air_release_fraction": the lab's value,
    "share": {signal: change / noise}, "limit": REDUCE_SHARE, "reduced": bool}``.
    """
    alpha = get_param(lab, AIR_PATH)
    if not alpha > 0:
        return None
    reduced_lab = with_params(lab, {AIR_PATH: 0.0})
    reduced = simulate_like(reduced_lab, meas)
    share = air_change(meas, full, reduced, names)
    check = {"air_release_fraction": alpha, "share": share, "limit": REDUCE_SHARE,
             "reduced": max(share.values(), default=0.0) < REDUCE_SHARE}
    return reduced_lab, reduced, check
