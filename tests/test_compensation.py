"""Supply-pressure flow-gain compensation of a loadframe's controller (issue 18).

Checked against closed forms, not against numbers the code printed:

* the compensated valve flow of the nonlinear rates against ``Q = Q_r u g sqrt((P_s - P_t - P_L)/dP_r)``,
  ``g = clip(sqrt(dP_nom / (P_m - P_t)), 1/g_max, g_max)`` (a critically lapped valve in steady flow has
  ``P_A = (P_s + P_t + P_L)/2``, so each open land passes ``k_land u sqrt((P_s - P_t - P_L)/2)``);
* the linear port's plant rows, at the moving operating point the linear model is taken at, against the
  Jacobian of the rates there (finite differences) -- the compensation's extra terms among them;
* the supply-pressure sensitivity of the chambers' flow cancelled at no load by an ideal transducer
  (the module's derivation: ``-q_A0/(2 dP_m0) + q_A0/(2 dP_m0) = 0``).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from linhydro.commands import STEP
from linhydro.components import Loadframe
from linhydro.components.base import LinearContext, NonlinearContext, fluid_row
from linhydro.components.loadframe import COL, STATES, compensation_gain, loadframe_rates
from linhydro.errors import LabError
from linhydro.fluid import Fluid

FLUID = Fluid(bulk_modulus=1.5e9, density=870.0, kinematic_viscosity=32e-6, air_release_fraction=0.0,
              entrained_air=0.002, entrained_air_exponent=1.0)
PS = 20.7e6
PT = 3e5
PSI = 6894.757293168


def _frame(**extra: object) -> Loadframe:
    table = {"node": "s", "piston_area": "5 in^2", "rod_mass": "20 kg", "stroke": "6 in",
             "dead_volume": "0.1 L", "viscous_friction": "2000 N*s/m", "valve_rated_flow": "15 gpm",
             "valve_rated_pressure_drop": "1000 psi", "valve_null_opening": 1e-6, "kp": "100 1/m", "ki": "2 1/(m*s)",
             "supply_compensation_limit": 2.0, "supply_compensation_drop": "2800 psi",
             "supply_transducer_time_constant": "2 ms", "command": {"kind": "hold"}}
    table.update(extra)
    return Loadframe.from_table("lf", table, "loadframe[0]")


def _row(lf: Loadframe, r: float) -> np.ndarray:
    """The frame's parameter row with its command a step to ``r`` at t = -1 s (r held from the start)."""
    ctx = NonlinearContext(FLUID, PT, PS, 4e-3, {}, lambda t, v: (0, 0))
    row = np.array(lf.nonlinear(ctx).row, dtype=float)
    row[COL.command], row[COL.c1], row[COL.c2] = STEP, r, -1.0
    return row


def _rates(lf: Loadframe, row: np.ndarray, ps: float, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(state rates, outputs (supply flow, spool, command)) of the rates function, its supply node ``ps``."""
    y = np.concatenate([[ps], states])
    dy = np.zeros(y.size)
    aux = np.zeros(3)
    loadframe_rates(0.0, row, np.array([0, -1], dtype=np.int64), y, 1, dy, np.zeros(1), np.zeros(1), aux, 0,
                    np.array(fluid_row(FLUID, PT)), np.zeros(1), np.zeros(1))
    return dy[1:], aux


@pytest.mark.parametrize("pm_psi, u_c, load_psi", [
    (2800.0 + PT / PSI, 0.3, 0.0),      # at the nominal drop: g = 1
    (2200.0, 0.3, 150.0),               # a dip: g = sqrt(2800/(2200 - 43.5)) = 1.14, with a load pressure
    (3200.0, 0.5, -100.0),              # above nominal: g < 1, a load assisting the motion
    (500.0, 0.3, 0.0),                  # a collapsed reading: g at its limit 2
    (1500.0, 0.8, 0.0),                 # g u_c = 1.09: the spool saturates at full opening
])
def test_the_compensated_valve_flow_is_the_closed_form(pm_psi, u_c, load_psi):
    lf = _frame(valve_bandwidth="0 Hz")
    pm, pl = pm_psi * PSI, load_psi * PSI
    g = min(max(math.sqrt(lf.supply_compensation_drop / (pm - PT)), 0.5), 2.0)
    assert g == pytest.approx(compensation_gain(pm - PT, lf.supply_compensation_drop, 2.0), rel=1e-15)
    pa, pb = (PS + PT + pl) / 2, (PS + PT - pl) / 2
    states = np.zeros(len(STATES))
    states[STATES.index("pA")], states[STATES.index("pB")] = pa, pb
    states[STATES.index("p_measured")] = pm
    _, (q_s, spool, _) = _rates(lf, _row(lf, u_c / lf.kp), PS, states)
    u = min(g * u_c, 1.0)
    q = lf.valve_rated_flow * u * math.sqrt((PS - PT - pl) / lf.valve_rated_pressure_drop)
    assert spool == pytest.approx(u, rel=1e-12)
    # the laminar blend leaves (p_cr/dp)^2/4 ~ 1e-7; the closed lands' null leakage ~ delta^2/u
    assert q_s == pytest.approx(q, rel=1e-5)


def test_the_transducer_lags_the_supply_and_compensation_off_is_the_plain_valve():
    lf = _frame(valve_bandwidth="0 Hz")
    states = np.zeros(len(STATES))
    states[STATES.index("pA")] = states[STATES.index("pB")] = (PS + PT) / 2
    pm = 2500.0 * PSI
    states[STATES.index("p_measured")] = pm
    dy, _ = _rates(lf, _row(lf, 0.002), PS, states)
    assert dy[STATES.index("p_measured")] == pytest.approx((PS - pm) / 2e-3, rel=1e-12)
    off = replace(lf, supply_compensation_limit=0.0)
    _, (q_off, spool_off, _) = _rates(off, _row(off, 0.002), PS, states)
    assert spool_off == pytest.approx(0.2, rel=1e-12)
    assert q_off == pytest.approx(lf.valve_rated_flow * 0.2 * math.sqrt((PS - PT) / lf.valve_rated_pressure_drop),
                                  rel=1e-5)


def _operating(lf: Loadframe, v0: float) -> tuple[np.ndarray, np.ndarray, object]:
    """The rates' row and states at the linear model's point (moving at v0), and the linear port.

    The controller's output there is u_c0 = u0 / g0: an error e = u_c0 / kp with the integral at 0
    and the derivative filter at its steady d = e tau (its term kd/tau (e - d/tau) is then 0); the
    dP feedback's high-pass at the steady load p_L0 (it passes none of it).
    """
    ctx = LinearContext(FLUID, {"s": PS}, {}, tank_pressure=PT, supply_flow="exact", velocity={lf.name: v0})
    op = lf.operating_state(PS, PT, v0)
    # the dP feedback's high-pass passes nothing of the steady load; without it the PID carries k p_L0 more
    pl0 = op["pa"] - op["pb"]
    filtered = lf.dp_feedback_time_constant > 0
    e = (op["u"] / lf.compensation_point(PS, PT)[0] + (0.0 if filtered else lf.dp_feedback_gain * pl0)) / lf.kp
    st = dict.fromkeys(STATES, 0.0)
    st.update(v=v0, pA=op["pa"], pB=op["pb"], derivative=e * lf.derivative_time_constant,
              spool=op["u"] if lf.valve_bandwidth else 0.0,
              p_measured=PS if lf.compensated and lf.supply_transducer_time_constant > 0 else 0.0,
              dp_filter=pl0 if filtered and lf.dp_feedback_gain else 0.0)
    return _row(lf, e), np.array([st[s] for s in STATES]), lf.linear(ctx)


@pytest.mark.parametrize("extra", [
    {},                                                                  # static valve, lagged transducer
    {"valve_bandwidth": "80 Hz", "ki": "5 1/(m*s)", "kd": "0.05 s/m"},  # spool dynamics, I and D terms
    {"supply_transducer_time_constant": "0 s"},                          # an ideal transducer
    {"supply_compensation_drop": "600 psi"},                             # g0 at its lower limit: no dg/dP
    {"dp_feedback_gain": "3e-7 1/Pa", "dp_feedback_time_constant": "20 ms"},          # dP stabilisation
    {"dp_feedback_gain": "3e-7 1/Pa", "valve_bandwidth": "80 Hz", "supply_compensation_limit": 0.0},
], ids=["static", "spool+pid", "ideal", "limited", "dp-highpass", "dp-plain"])
def test_the_linear_port_is_the_rates_jacobian_at_the_moving_operating_point(extra):
    # The linear model is taken at a frame moving at v0 (not a rest point of the rates): at that
    # state, with the controller's output u_c0 = u0/g0 from its error, the rates' Jacobian in the
    # states and the supply pressure must be the port's A and its supply column -- the
    # compensation's g0 and its -u0/(2 dP_m0) through the transducer among them.
    lf = _frame(**extra)
    v0 = 0.04
    row, x0, lp = _operating(lf, v0)
    dy0, _ = _rates(lf, row, PS, x0)
    names = list(lp.states)
    idx = [STATES.index(n) for n in names]
    # the point is steady in everything but x (it moves at v0) and the integral (it integrates e)
    for k, n in zip(idx, names, strict=True):
        if n not in ("x", "integral"):
            assert abs(dy0[k]) <= 1e-6 * max(abs(dy0).max(), 1.0), n
    A = np.zeros((len(names), len(names)))
    b = np.zeros(len(names))
    for j, k in enumerate(idx):
        h = 1e-7 * max(abs(x0[k]), 1e-3)
        xp, xm = x0.copy(), x0.copy()
        xp[k] += h
        xm[k] -= h
        A[:, j] = (_rates(lf, row, PS, xp)[0] - _rates(lf, row, PS, xm)[0])[idx] / (2 * h)
    h = 1e-7 * PS
    b[:] = (_rates(lf, row, PS + h, x0)[0] - _rates(lf, row, PS - h, x0)[0])[idx] / (2 * h)
    # in the states' own sizes (metres of stroke, pascals of supply ...), so that a small entry in a
    # row of large ones (the transducer's pull on a chamber beside the piston's) is compared too
    size = np.array([{"x": 0.1, "v": 1.0, "integral": 0.1, "derivative": 1e-4, "spool": 1.0}.get(n, PS)
                     for n in names])
    sa, sl = A * size / size[:, None], lp.A * size / size[:, None]
    assert np.allclose(sa, sl, rtol=1e-5, atol=1e-7 * np.abs(sl).max()), (names, sa - sl)
    sb, sl = b * PS / size, lp.B[:, 0] * PS / size
    assert np.allclose(sb, sl, rtol=1e-5, atol=1e-7 * np.abs(sl).max()), (names, sb, sl)
    if extra.get("supply_compensation_drop"):
        assert lf.compensation_point(PS, PT) == (0.5, 0.0)


def test_an_ideal_transducer_cancels_the_supply_sensitivity_at_no_load():
    # No friction, no load: the load flow's supply column (q_A - q_B)/2 vanishes (module docstring);
    # without the compensation it is the valve's Kps = Q_L0 / (2 (P_s0 - P_t)) (Merritt's closed form).
    lf = _frame(viscous_friction="0 N*s/m", supply_transducer_time_constant="0 s")
    v0 = 0.04
    ctx = LinearContext(FLUID, {"s": PS}, {}, tank_pressure=PT, supply_flow="exact", velocity={lf.name: v0})
    op = lf.operating_state(PS, PT, v0)
    v_half = lf.dead_volume + lf.piston_area * lf.stroke / 2
    ca, cb = (v_half * FLUID.compressibility(op[k]) for k in ("pa", "pb"))

    def kps(frame: Loadframe) -> float:
        lp = frame.linear(ctx)
        b = lp.B[:, 0]
        return (b[lp.states.index("pA")] * ca - b[lp.states.index("pB")] * cb) / 2

    off = replace(lf, supply_compensation_limit=0.0)
    assert kps(off) == pytest.approx(lf.piston_area * v0 / (2 * (PS - PT)), rel=1e-4)
    assert abs(kps(lf)) <= 1e-6 * kps(off)


@pytest.mark.parametrize("tau", ["2 ms", "0 s"])
def test_transducer_noise_moves_the_error_by_the_compensations_spool_term(tau):
    # between the integral's corner (ki/kp = 0.02 rad/s) and the loop's bandwidth (~50 rad/s) the
    # loop holds the spool's disturbance -u0/(2 dP_m0) n with its own gain g0 kp: e/n = u0/(2 dP_m0 g0 kp)
    lf = _frame(supply_transducer_time_constant=tau)
    v0 = 0.04
    ctx = LinearContext(FLUID, {"s": PS}, {}, tank_pressure=PT, supply_flow="exact", velocity={lf.name: v0})
    u0 = lf.operating_state(PS, PT, v0)["u"]
    g0 = lf.compensation_point(PS, PT)[0]
    closed = u0 / (2 * (PS - PT) * g0 * lf.kp)
    e = lf.transducer_noise_response(ctx, np.array([0.3]))[0]
    # the loop's finite gain at 0.3 Hz leaves ~(1.9/50)^2/2 ~ 0.1 %
    assert abs(e) == pytest.approx(closed, rel=5e-3)
    assert np.all(replace(lf, supply_compensation_limit=0.0).transducer_noise_response(ctx, np.array([0.3])) == 0)


@pytest.mark.parametrize("key, value, words", [
    ("supply_compensation_limit", 0.5, "gain limit >= 1"),
    ("supply_compensation_drop", "0 psi", "nominal drop"),
    ("supply_compensation_limit", 20.0, "maximum"),
])
def test_a_bad_compensation_is_refused_in_one_sentence(key, value, words):
    table = {"supply_compensation_drop": "3000 psi", key: value}
    with pytest.raises(LabError) as err:
        _frame(**table)
    assert key in str(err.value) and words in str(err.value)
