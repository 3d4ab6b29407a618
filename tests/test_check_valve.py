"""The check valve (linhydro.components.check_valve) against its closed forms.

The sample is an inline check valve as a data sheet states one: 1/2 in seat, cracking 5 psi, full
flow at cracking + 30 psi (Parker's C-series publish 5/25/65 psi crackings and curves of this
shape).  The closed forms are written here from the physics, not read from the module: the open
seat's turbulent law ``Q = Cd A sqrt(2 dp/rho)`` (seed Eq. 2.2.1), no poppet flow below cracking,
the smoothstep's value 1/2 at mid-lift.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from linhydro.components.check_valve import CheckValve
from linhydro.errors import LabError
from linhydro.fluid import Fluid
from linhydro.lab import lab_from_dict
from linhydro.operating import operating_point

PSI = 6894.757293168
FLUID = Fluid(bulk_modulus=1.5e9, density=870.0, kinematic_viscosity=32e-6)
TABLE = {"from": "a", "to": "b", "cracking_pressure": "5 psi", "full_open_rise": "30 psi", "diameter": "0.5 in"}


def _valve(**over):
    table = {k: v for k, v in {**TABLE, **over}.items() if v is not None}
    return CheckValve.from_table("cv", table, "check_valve.cv")


def test_units_at_the_edge():
    cv = _valve()
    assert cv.cracking_pressure == pytest.approx(5 * PSI, rel=1e-12)
    assert cv.full_open_rise == pytest.approx(30 * PSI, rel=1e-12)
    assert cv.diameter == pytest.approx(0.0127, rel=1e-12)
    by_area = _valve(diameter=None, area=f"{math.pi * 0.25 ** 2 / 4} in^2")
    assert by_area.diameter == pytest.approx(0.25 * 0.0254, rel=1e-12)


@pytest.mark.parametrize(("over", "field"), [
    ({"cracking_pressure": None}, "check_valve.cv.cracking_pressure"),
    ({"full_open_rise": "-3 psi"}, "check_valve.cv.full_open_rise"),
    ({"area": "0.2 in^2"}, "check_valve.cv.diameter"),           # both diameter and area
    ({"diameter": None}, "check_valve.cv.diameter"),             # neither
    ({"cracking_pressure": "5 gpm"}, "check_valve.cv.cracking_pressure"),
    ({"to": "a"}, "check_valve.cv.to"),
])
def test_bad_input_is_one_sentence_naming_the_field(over, field):
    table = {k: v for k, v in {**TABLE, **over}.items() if v is not None}
    with pytest.raises(LabError) as err:
        CheckValve.from_table("cv", table, "check_valve.cv")
    assert err.value.field.startswith(field), err.value
    msg = err.value.message.strip()
    assert msg.endswith(".") and msg.count(". ") == 0, msg


def test_no_flow_below_cracking_reverse_blocked():
    cv = _valve()
    g = cv.leakage
    for dp in (-3000 * PSI, -1.0, 0.0, 1.0, 4.999 * PSI):
        assert cv.flow(dp, FLUID) == pytest.approx(g * dp, abs=1e-30)     # the seat's leakage only
    # the leak is what a poppet seat's data sheet allows: ~1 cm^3/min at 3000 psi (1e-15 m^3/(s Pa))
    assert abs(cv.flow(-3000 * PSI, FLUID)) * 6e7 < 2.0


def test_fully_open_is_the_seat_orifice():
    cv = _valve()
    k = 0.6 * math.pi * 0.0127 ** 2 / 4 * math.sqrt(2 / 870.0)
    q_cr = 12.0 * 32e-6 * math.pi * 0.0127 / 4            # the laminar transition, Re_cr = 12
    p_cr = (q_cr / k) ** 2
    for dp in (35 * PSI, 60 * PSI, 500 * PSI, 3000 * PSI):
        q = k * math.sqrt(dp)
        # the laminar blend's relative deficit is (p_cr/dp)^2/4 (1e-10 here); the leak adds G dp
        tol = (p_cr / dp) ** 2 / 4 + cv.leakage * dp / q + 1e-12
        assert cv.flow(dp, FLUID) == pytest.approx(q, rel=tol)


def test_mid_lift_passes_half_the_open_seat_flow_and_the_law_is_monotone():
    cv = _valve()
    dp = (5 + 15) * PSI                                     # u = 1/2: S(1/2) = 1/2 exactly
    k = 0.6 * math.pi * 0.0127 ** 2 / 4 * math.sqrt(2 / 870.0)
    assert cv.flow(dp, FLUID) == pytest.approx(0.5 * k * math.sqrt(dp) + cv.leakage * dp, rel=1e-9)
    grid = np.linspace(-100 * PSI, 100 * PSI, 20001)
    q = np.array([cv.flow(x, FLUID) for x in grid])
    assert np.all(np.diff(q) > 0)                           # strictly: one operating point per flow


def _lab(extra: dict | None = None, amplitude: str = "10 mm") -> dict:
    """A 3000 psi / 30 gpm HPU, a check valve at its outlet, one frame on 5 in^2 tracking a 1 Hz sine."""
    return {
        "lab": {"name": "check_valve_at_pump"},
        "fluid": {"bulk_modulus": "1.5 GPa", "density": "870 kg/m^3", "kinematic_viscosity": "32 cSt"},
        "hpu": {"node": "hpu", "set_pressure": "3000 psi", "max_flow": "30 gpm", "leakage": "0.5 gpm",
                "kp": "1e-9 m^3/(s*Pa)", "ki": "2e-8 m^3/(s^2*Pa)"},
        "check_valve": [{"name": "cv_pump", "from": "hpu", "to": "p1", "cracking_pressure": "5 psi",
                         "full_open_rise": "30 psi", "diameter": "0.5 in", **(extra or {})}],
        "line": [{"name": "hose", "from": "p1", "to": "lf", "length": "3 m", "inner_diameter": "1 in"}],
        "loadframe": [{"name": "lf", "node": "lf", "piston_area": "5 in^2", "stroke": "6 in", "rod_mass": "20 kg",
                       "valve_rated_flow": "15 gpm", "valve_rated_pressure_drop": "1000 psi", "kp": "100 1/m",
                       "command": {"kind": "sine", "amplitude": amplitude, "frequency": "1 Hz"}}],
    }


@pytest.mark.parametrize(("extra", "amplitude", "lifted"), [
    ({}, "10 mm", "part"),                                       # 2 gpm through a 1/2 in seat: part lift
    ({"diameter": "3/16 in", "full_open_rise": "2 psi"}, "40 mm", "full"),
])
def test_operating_drop_at_the_pump_outlet_solves_the_lift_law(extra, amplitude, lifted):
    # the frame's mean draw Q passes the valve: its drop solves S((dp - p_c)/dp_x) K sqrt(dp) + G dp = Q,
    # the law written here from the module docstring; the laminar blend left out is (p_cr/dp)^2/4 < 1e-10
    from scipy.optimize import brentq

    lab = lab_from_dict(_lab(extra, amplitude))
    op = operating_point(lab)
    cv = lab.of("check_valve")[0]
    q = op.flow["cv_pump"]
    assert q == pytest.approx(op.flow["lf"], rel=1e-12) and q > 0
    k = 0.6 * math.pi * cv.diameter ** 2 / 4 * math.sqrt(2 / lab.fluid.density)
    pc, dx = cv.cracking_pressure, cv.full_open_rise

    def law(dp):
        u = min(max((dp - pc) / dx, 0.0), 1.0)
        return u ** 3 * (10 - 15 * u + 6 * u ** 2) * k * math.sqrt(dp) + cv.leakage * dp - q

    expected = brentq(law, pc, pc + dx + (q / k) ** 2, xtol=1e-9, rtol=1e-14)
    dp = op.pressure_drop["cv_pump"]
    assert dp == pytest.approx(expected, rel=1e-9)
    assert (dp > pc + dx) == (lifted == "full") and dp > pc
    assert op.pressure["p1"] == pytest.approx(op.pressure["hpu"] - dp, rel=1e-12)


def test_a_nonlinear_run_never_passes_reverse_flow():
    # a 1 Hz, 10 mm sine: the valve's flow follows the frame's draw and never reverses (the seat's
    # leak, 1e-15 m^3/(s Pa) x its largest reverse drop, aside); over a whole period it carries what the
    # frame draws, to the oil the hose between stores as its pressure changes: C dp ~ 1e-12 m^3/Pa x
    # 1e4 Pa = 1e-8 m^3, 1e-4 of the period's 1.3e-4 m^3 (the tolerance: 1e-3)
    from nonlinear.model import simulate

    lab = lab_from_dict(_lab())
    res = simulate(lab, 2.0)
    cv = lab.of("check_valve")[0]
    q, dp = res.signals["cv_pump.flow"], res.signals["cv_pump.dp"]
    assert q.min() >= cv.leakage * min(dp.min(), 0.0) - 1e-18
    assert q.max() > 1e-4                                         # it does open (0.21 L/s at the peaks)
    shut = dp < cv.cracking_pressure
    assert shut.any() and np.all(np.abs(q[shut] - cv.leakage * dp[shut]) <= 1e-18)
    window = res.t >= 1.0                                         # the second period
    v_cv = np.trapezoid(q[window], res.t[window])
    v_lf = np.trapezoid(res.signals["lf.flow"][window], res.t[window])
    assert v_cv == pytest.approx(v_lf, rel=1e-3)
