"""dP stabilisation of a loadframe's controller: the hydraulic mode's damping, against the closed form.

Feeding the actuator's differential pressure back into the spool command, ``u -= k (p_A - p_B)``,
adds ``k Kq`` to the valve's flow-pressure coefficient; the hydraulic mode's damping ratio
``zeta_h = (K_ce / A) sqrt(beta m / V_t)`` (Merritt, *Hydraulic Control Systems*, 1967, the
valve-controlled piston) grows by ``k Kq / A sqrt(beta m / V_t)``.  A frame with no friction,
resting at null, has almost none: its position loop pushes the mode across the imaginary axis
(the servo's ``K_v < 2 zeta_h omega_h``), and the dP feedback brings it back.  The nonlinear law is
tied to the linear port in ``tests/test_compensation.py`` (the rates' Jacobian) and
``tests/test_kinds.py`` (the registry's sample switches it on).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from linhydro.components import Loadframe
from linhydro.components.base import LinearContext
from linhydro.fluid import Fluid

FLUID = Fluid(bulk_modulus=1.5e9, density=870.0, kinematic_viscosity=32e-6, air_release_fraction=0.0,
              entrained_air=0.0, entrained_air_exponent=1.0)
PS, PT = 20.7e6, 3e5


def _frame() -> Loadframe:
    return Loadframe.from_table("lf", {"node": "s", "piston_area": "5 in^2", "rod_mass": "20 kg", "stroke": "6 in",
                                       "dead_volume": "0.1 L", "valve_rated_flow": "15 gpm",
                                       "valve_rated_pressure_drop": "1000 psi", "valve_null_opening": 1e-6,
                                       "kp": "100 1/m", "ki": "2 1/(m*s)", "command": {"kind": "hold"}},
                                "loadframe[0]")


def _hydraulic_mode(lf: Loadframe, ctx: LinearContext) -> complex:
    ev = np.linalg.eigvals(lf.linear(ctx).A)
    return complex(ev[np.argmax(np.abs(ev.imag))])


@pytest.mark.parametrize("k", [3e-8, 1e-7])
def test_dp_feedback_adds_k_kq_to_the_hydraulic_modes_damping(k):
    lf = _frame()
    ctx = LinearContext(FLUID, {"s": PS}, {}, tank_pressure=PT, supply_flow="exact", velocity={lf.name: 0.0})
    p0, p1 = _hydraulic_mode(lf, ctx), _hydraulic_mode(replace(lf, dp_feedback_gain=k), ctx)
    zeta = lambda p: -p.real / abs(p)  # noqa: E731
    kq = lf.coefficients(ctx)[0]
    vt = 2 * (lf.dead_volume + lf.piston_area * lf.stroke / 2)
    expected = k * kq / lf.piston_area * math.sqrt(FLUID.bulk_modulus * lf.rod_mass / vt)
    # the position loop's own shift of the mode is the same with and without: the difference is the
    # feedback's (to the loop's coupling, a few per cent)
    assert zeta(p1) - zeta(p0) == pytest.approx(expected, rel=0.03)
    assert abs(p0) / (2 * math.pi) == pytest.approx(lf.hydraulic_frequency(FLUID.bulk_modulus), rel=0.01)
    assert p0.real > 0 > p1.real        # unstable without it, stable with it


def test_a_high_pass_keeps_the_mode_damped_and_is_a_state_of_its_own():
    # at the hydraulic mode (338 Hz) a 50 ms high-pass passes the feedback whole (at DC it passes none: a
    # static load is not fed back)
    lf = replace(_frame(), dp_feedback_gain=1e-7)
    ctx = LinearContext(FLUID, {"s": PS}, {}, tank_pressure=PT, supply_flow="exact", velocity={lf.name: 0.0})
    hp = replace(lf, dp_feedback_time_constant=0.05)
    p_plain, p_hp = _hydraulic_mode(lf, ctx), _hydraulic_mode(hp, ctx)
    assert p_hp == pytest.approx(p_plain, rel=0.02)
    assert "dp_filter" in hp.linear(ctx).states and "dp_filter" not in lf.linear(ctx).states
