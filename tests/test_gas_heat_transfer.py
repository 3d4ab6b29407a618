"""The accumulator's gas heat transfer (thermal time-constant model) against closed forms.

The accumulator's own rates (the very function the kernel compiles in) drive a node that holds
only it, fed a prescribed oil flow, so its gas volume follows a prescribed ramp; the oil is made
stiff (bulk modulus 1e15 Pa, no air) so the gas's volume is the oil's.  Closed forms of the ideal
gas (:mod:`linhydro.components.accumulator`):

* tau -> 0: isothermal, ``p V = P_pre V_T``; the temperature lags by ``(gamma-1) tau |dV/dt| / V``
  (relative), 4e-5 here: tolerance 1e-3;
* tau -> infinity: adiabatic, ``p V^1.4 = P_pre V_T^1.4``; the heat let in over the ramp is
  ``t_ramp / tau`` = 1e-6 of the gas's energy: tolerance 1e-4;
* at fixed volume after a fast compression, ``m c_v dT/dt = (m c_v / tau)(T_w - T)`` and ``p ~ T``:
  ``p - P_pre V_T / V`` decays as ``exp(-t/tau)`` exactly; the integrator's rtol 1e-10 sets the
  tolerance (1e-6 of the step's size).

And in the whole nonlinear model (ZeMA rig, 0.6 s, the window the precharge's evidence sits in), the
option with tau small or large gives the polytropic law's pressures at n = 1 or 1.4.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from linhydro.components import Accumulator
from linhydro.components.accumulator import COL, GAMMA_N2, accumulator_rates
from linhydro.components.base import fluid_row
from linhydro.fluid import Fluid

V_T = 4e-3          # 4 L
P_PRE = 100e5       # 100 bar
P0 = 150e5          # the node's pressure at rest
STIFF = Fluid(bulk_modulus=1e15, density=870.0, kinematic_viscosity=32e-6, air_release_fraction=0.0,
              entrained_air=0.0, entrained_air_exponent=1.0)


def _acc(tau: float) -> Accumulator:
    return Accumulator.from_table("acc", {"node": "n", "volume": f"{V_T} m^3", "precharge": f"{P_PRE} Pa",
                                          "thermal_time_constant": f"{tau} s"}, "accumulator[0]")


def _run(tau: float, flow, t_end: float, t_eval: np.ndarray):
    """Integrate [p, sigma] of the node holding only the accumulator, ``flow(t)`` [m^3/s] into it."""
    acc = _acc(tau)
    row = np.array([0.0] * len(COL))
    row[COL.volume], row[COL.precharge], row[COL.min_gas_volume] = V_T, P_PRE, 0.02 * V_T
    row[COL.thermal_time_constant], row[COL.gamma] = tau, GAMMA_N2
    fl = np.array(fluid_row(STIFF, 0.0))
    nodes = np.array([0], dtype=np.int64)

    def f(t, y):
        dy, qin, cap, aux = np.zeros(2), np.zeros(1), np.zeros(1), np.zeros(1)
        accumulator_rates(t, row, nodes, y, 1, dy, qin, cap, aux, 0, fl, np.zeros(1), np.zeros(1))
        dy[0] = (qin[0] + flow(t)) / cap[0]
        return dy

    form = acc.nonlinear(_ctx())
    y0 = [P0, *acc.nonlinear_initial(form, {"n": P0}, 0.0)]
    sol = solve_ivp(f, (0.0, t_end), y0, method="Radau", rtol=1e-10, atol=[1e-6, 1e-12], t_eval=t_eval)
    assert sol.success
    return sol


def _ctx():
    from linhydro.components.base import NonlinearContext

    return NonlinearContext(STIFF, 0.0, P0, 1e-3, {}, lambda t, v: (0, 0))


V0 = V_T * P_PRE / P0          # the gas at rest (isothermal at the wall's temperature)
Q_RAMP = 0.3 * V0              # the oil pushed in over the ramp [m^3]


def _gas_volume(t: np.ndarray, t_ramp: float) -> np.ndarray:
    return V0 - Q_RAMP * np.minimum(t, t_ramp) / t_ramp


def test_the_state_at_rest_is_the_gas_at_the_walls_temperature():
    acc = _acc(1.0)
    form = acc.nonlinear(_ctx())
    assert form.states == ("gas_entropy",) and form.outputs == ("gas_temperature_ratio",)
    (sigma,) = acc.nonlinear_initial(form, {"n": P0}, 0.0)
    assert sigma == pytest.approx(-(GAMMA_N2 - 1) * math.log(P0 / P_PRE), rel=1e-12)
    # without the option: no state, the polytropic law as before
    assert _acc(0.0).nonlinear(_ctx()).states == ()


@pytest.mark.parametrize(("tau", "exponent", "tol"), [(1e-4, 1.0, 1e-3), (1e6, GAMMA_N2, 1e-4)],
                         ids=["isothermal", "adiabatic"])
def test_a_volume_ramp_follows_the_limit_laws(tau, exponent, tol):
    t_ramp = 1.0
    t = np.linspace(0.0, t_ramp, 21)
    sol = _run(tau, lambda _t: Q_RAMP / t_ramp if _t < t_ramp else 0.0, t_ramp, t)
    v = _gas_volume(t, t_ramp)
    invariant = sol.y[0] * v ** exponent / (P0 * V0 ** exponent)
    assert np.max(np.abs(invariant - 1.0)) < tol
    # and the other law does not hold (the test can tell the two apart): p rises 1.43x against 1.65x
    other = 1.0 if exponent > 1 else GAMMA_N2
    assert abs(sol.y[0, -1] * v[-1] ** other / (P0 * V0 ** other) - 1.0) > 0.1


def test_after_a_fast_compression_the_pressure_relaxes_with_tau_to_the_isothermal_value():
    tau, t_ramp = 2.0, 0.01
    t = np.concatenate([[t_ramp], np.linspace(0.1, 8.0, 40)])
    sol = _run(tau, lambda _t: Q_RAMP / t_ramp if _t < t_ramp else 0.0, 8.0, t)
    p_iso = P_PRE * V_T / (V0 - Q_RAMP)
    p1 = sol.y[0, 0]
    # the fast compression is (nearly) adiabatic: within t_ramp/tau of (V0/V)^1.4
    assert p1 == pytest.approx(P0 * (V0 / (V0 - Q_RAMP)) ** GAMMA_N2, rel=2 * t_ramp / tau)
    expected = p_iso + (p1 - p_iso) * np.exp(-(t - t_ramp) / tau)
    assert np.max(np.abs(sol.y[0] - expected)) < 1e-6 * (p1 - p_iso)


def test_in_the_nonlinear_model_the_limits_are_the_polytropic_laws():
    """tau = 1 ms is n = 1; tau = 1e5 s is n = 1.4 *from the isothermal rest*: at rest the gas is at
    the wall's temperature, ``V_0 = V_T P_pre / p_0``, where the polytropic law at rest has
    ``V_T (P_pre/p_0)^(1/1.4)``; the adiabatic law from ``V_0`` is the polytropic one with the
    precharge ``p_0 (P_pre/p_0)^1.4`` (same ``V_0``, same ``p V^1.4``)."""
    from linhydro.lab import load_lab
    from nonlinear.calibration.paths import with_params
    from nonlinear.model import simulate

    lab = load_lab("zema_rig")
    acc = lab.accumulators[0]
    node, path = f"{acc.ports[0]}.pressure", f"accumulator.{acc.name}"

    def run(values):
        res = simulate(with_params(lab, values), 0.6, sample_rate=200.0)
        assert res.success, values
        return res

    small, large = run({f"{path}.thermal_time_constant": 1e-3}), run({f"{path}.thermal_time_constant": 1e5})
    p0 = large.signals[node][0]
    iso = run({f"{path}.polytropic_exponent": 1.0})
    adiabatic = run({f"{path}.polytropic_exponent": 1.4, f"{path}.precharge": p0 * (acc.precharge / p0) ** 1.4})
    swing = np.ptp(iso.signals[node])
    assert swing > 1e5           # the accumulator is worked: its law shows
    for poly, thermal in ((iso, small), (adiabatic, large)):
        # tau = 1 ms against a 0.6 s window, tau = 1e5 s: O(tau/t) and O(t/tau), and the solvers' rtol 1e-5
        assert np.max(np.abs(poly.signals[node] - thermal.signals[node])) < 0.005 * swing
    # and the two limits differ by far more than that
    assert np.max(np.abs(small.signals[node] - large.signals[node])) > 0.05 * swing
    ratio = small.signals[f"{acc.name}.gas_temperature_ratio"]
    assert np.max(np.abs(ratio - 1.0)) < 1e-3
    assert np.max(large.signals[f"{acc.name}.gas_temperature_ratio"]) > 1.02     # compressed, it warms
