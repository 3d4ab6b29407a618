"""Linear and nonlinear ripple agree by default on every built-in example (issue 14 item 3).

For each example with a sine-tracking frame (the disturber of the ripple: its 4-way valve draws
``A |v|``, harmonics at 2f, 4f, 6f), the linear prediction
(:func:`linhydro.ripple_prediction.ripple_prediction`, the lab's default line model: distributed
lines with the friction the lab's lines declare, steady by default) is held against the nonlinear run's spectral
amplitude at the frame's node, read with the lock-in :func:`nonlinear.measures.ripple_amplitude`
over whole periods.  Both use the lab file as written: every default is the tool's.

Tolerance: 1 dB on each harmonic that carries the ripple (at least 10 % of the largest); measured
within 0.3 dB with the default steady friction, 0.25 dB with every line at
``unsteady_friction`` 1.  The smaller harmonics (0.04-2 psi here, under 5 % of the ripple) are
where the linear model's ideal ``A |v|`` flow source leaves out the valve's own square-root law
and the orifices' and gas laws' curvature, and a 1.5 s window still holds some of the start-up:
they differ by up to 3 dB (2.3 dB at 30 Hz in the two-station lab; a 0.04 psi component of the
2 gal close-coupled case), so they are held only to being small in the nonlinear run too (under
10 % of its largest).
"""

from __future__ import annotations

import math

import pytest

from linhydro.commands import Sine, Step
from linhydro.lab import list_examples, load_lab
from linhydro.network import Network
from linhydro.ripple_prediction import ripple_prediction
from nonlinear.measures import Traces, ripple_amplitude
from nonlinear.model import simulate

SINE_EXAMPLES = [n for n in list_examples() if any(isinstance(lf.command, Sine) for lf in load_lab(n).loadframes)]


def test_every_example_with_a_sine_is_compared():
    # the seed's cases and their Simscape twins, the return-line lab and the two-station HSM lab
    assert len(SINE_EXAMPLES) >= 16 and "two_stations_hsm" in SINE_EXAMPLES


@pytest.mark.parametrize("name", SINE_EXAMPLES)
def test_linear_and_nonlinear_ripple_agree_at_the_disturbers_harmonics(name):
    lab = load_lab(name)
    steps = [lf.command.time for lf in lab.loadframes if isinstance(lf.command, Step)]
    t1 = min([*steps, 2.6]) - 0.1                 # before any step; the start-up has settled by 1 s
    sim = simulate(lab, t1)
    tr = Traces(sim.t, sim.signals)
    pred = ripple_prediction(Network(lab), harmonics=3)
    for lf in (lf for lf in lab.loadframes if isinstance(lf.command, Sine)):
        node = lf.ports[0]
        rows = [r for r in pred if r["source"] == lf.name]
        lin = {r["frequency_hz"]: r["pressure_amplitude"][node] for r in rows}
        nl = {fh: ripple_amplitude(tr, f"{lf.name}.pressure", t1 - math.floor((t1 - 1.0) * fh) / fh, t1, fh)
              for fh in lin}                                    # whole periods of each harmonic
        for fh in lin:
            if lin[fh] >= 0.1 * max(lin.values()):
                db = 20 * math.log10(nl[fh] / lin[fh])
                assert abs(db) < 1.0, (lf.name, fh, lin[fh], nl[fh], db)
            else:
                assert nl[fh] < 0.1 * max(nl.values()), (lf.name, fh, lin[fh], nl[fh])
