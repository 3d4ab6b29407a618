"""The model's outputs read in one compiled loop (``nonlinear.kernel.outputs_loop``) are the RHS's own.

``nonlinear.model._record`` reads every component's outputs (flows, pressure drops, spool, command) by
calling the kernel at each output sample: in one compiled loop where the kernel is compiled, else
sample by sample through the plain-Python kernel.  Both read the same law, so they must agree.
"""

import numpy as np

from linhydro.lab import load_lab
from nonlinear import model
from nonlinear.kernel import make_kernel, outputs_loop


def test_the_compiled_output_loop_reads_what_the_plain_kernel_writes():
    # the return-lines lab: line flows, a relief valve, return nodes through 0 bar (released air)
    sim = model.simulate(load_lab("seed_baseline_return_lines"), 0.2, sample_rate=2000.0)
    plant = sim.plant
    compiled, is_compiled = make_kernel(True)
    plain, _ = make_kernel(False)
    assert is_compiled and outputs_loop() is not None
    fast = model._record(plant, compiled, sim.t, sim.states, plant.n_aux)
    slow = model._record(plant, plain, sim.t, sim.states, plant.n_aux)
    assert fast.keys() == slow.keys() and len(fast) > 10
    for name, y in slow.items():
        # the same operations in compiled and interpreted arithmetic: equal to a few ulps
        np.testing.assert_allclose(fast[name], y, rtol=1e-10, atol=1e-12 * max(float(np.abs(y).max()), 1e-30),
                                   err_msg=name)
    # and they are the signals simulate() returned
    for name, y in sim.signals.items():
        np.testing.assert_array_equal(fast[name], y, err_msg=name)
