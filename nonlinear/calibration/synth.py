"""Synthetic "measured" data: the nonlinear model with hidden changes, seen through real sensors.

``synthesize`` runs the lab with parameters the lab file does not declare (the hidden effect),
then samples chosen signals like a data-acquisition system would: a sample rate, Gaussian noise,
an ADC's quantisation and a small offset.  ``linhydro synth`` writes the result as a CSV in the
form :func:`nonlinear.calibration.data.read_measurements` reads.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from linhydro.errors import LabError
from linhydro.lab import Lab
from nonlinear.calibration.data import Measurements, write_signals_csv
from nonlinear.calibration.fit import TIGHT_ATOL_SCALE, recorded
from nonlinear.calibration.paths import with_params
from nonlinear.model import simulate

__all__ = ["Sensor", "DEFAULT_SENSORS", "synthesize", "write_csv"]


@dataclass(frozen=True)
class Sensor:
    """A transducer: noise (1 sigma), quantisation step and offset, in SI."""

    noise: float
    step: float
    offset: float


#: Typical lab transducers: a 5000 psi pressure sensor (0.05 % noise, 16-bit), an LVDT, a flowmeter.
DEFAULT_SENSORS = {
    "pressure": Sensor(noise=17e3, step=34.5e6 / 65536, offset=10e3),
    "position": Sensor(noise=2e-6, step=0.2 / 65536, offset=5e-6),
    "command": Sensor(noise=0.0, step=0.0, offset=0.0),
    "flow": Sensor(noise=2e-6, step=2e-3 / 4096, offset=0.0),
}


#: the synthetic truth's relative tolerance: its integration error must be far below what a fit at
#: :data:`~nonlinear.calibration.fit.FIT_RTOL` resolves, or the loop reads it as an effect.  At
#: :data:`~nonlinear.calibration.fit.TIGHT_RTOL` (1e-6) the seed baseline's 10 s benchmark record
#: (``python benchmarks/bench_loop.py``) gave a compensator gain 0.16 % off the lab's, 23.6 BIC
#: points, its interval excluding the truth, and a precharge interval missing its truth by 2e-5; at
#: 1e-8 the loop finds the precharge alone, its interval holding the truth
#: (benchmarks/make_outside_recording.py makes its truth at 1e-8 too)
TRUTH_RTOL = 1e-8


def synthesize(lab: Lab, hidden: dict[str, float], signals: list[str], t_end: float, rate: float = 500.0,
               sensors: dict[str, Sensor] | None = None, seed: int = 0) -> Measurements:
    """Simulate ``lab`` with the ``hidden`` parameter values and sample ``signals`` as measured.

    The truth is integrated at :data:`TRUTH_RTOL` (atol_scale
    :data:`~nonlinear.calibration.fit.TIGHT_ATOL_SCALE`), far tighter than any fit.
    """
    truth = with_params(lab, hidden) if hidden else lab
    sim = simulate(truth, t_end, rtol=TRUTH_RTOL, atol_scale=TIGHT_ATOL_SCALE, sample_rate=rate)
    rng = np.random.default_rng(seed)
    sensors = {**DEFAULT_SENSORS, **(sensors or {})}
    out = {}
    for name in signals:
        if name not in sim.signals:
            raise LabError("--signals", f"the model has no signal {name!r}; it has {', '.join(sorted(sim.signals))}.")
    true = recorded(truth, sim, signals)        # through the truth's transducers (a hidden lag ...)
    for name in signals:
        qty = name.rpartition(".")[2]
        s = sensors.get(qty, Sensor(0.0, 0.0, 0.0))
        y = true[name] + s.offset + s.noise * rng.standard_normal(sim.t.size)
        if s.step > 0:
            y = np.round(y / s.step) * s.step
        out[name] = y
    return Measurements(sim.t.copy(), out, f"synthetic: {lab.name} with {hidden}")


def write_csv(m: Measurements, path: Path, overwrite: bool = False) -> None:
    """Write measurements as CSV in SI with units in the header."""
    write_signals_csv(m.t, m.signals, path, overwrite, comment=m.source)
