"""Return lines: the valves discharge into them, the return accumulators act, the oil releases air
below atmospheric pressure.  (The kernel-against-network tie of a lab with return lines is in
tests/test_nonlinear.py, parametrised with ``seed_baseline_return_lines``.)"""

from __future__ import annotations

import copy
import tomllib

import pytest

from linhydro.errors import LabError
from linhydro.lab import example_path, lab_from_dict, load_lab
from linhydro.lines import darcy_drop
from linhydro.operating import operating_point
from nonlinear.calibration.paths import with_params
from nonlinear.model import simulate

BAR = 1e5


def test_return_pressures_are_the_return_lines_drops():
    """Each return node sits above the tank by the friction of the lines between (Darcy, Eq. 2.2.5)."""
    lab = load_lab("seed_baseline_return_lines")
    op = operating_point(lab)
    f = lab.fluid
    q1, q2 = op.flow["lf1"], op.flow["lf2"]

    def drop(name: str, q: float) -> float:
        ln = lab.component(name)
        return darcy_drop(q, ln.length, ln.inner_diameter, f.density, f.kinematic_viscosity,
                          ln.roughness / ln.inner_diameter)

    wall = drop("return_hose", q1 + q2)
    assert op.pressure["wall_return"] == pytest.approx(wall, rel=1e-9)
    assert op.pressure["lf1_return"] == pytest.approx(wall + drop("return_1", q1 + q2), rel=1e-9)
    assert op.pressure["lf2_return"] == pytest.approx(wall + drop("return_1", q1 + q2) + drop("return_2", q2),
                                                      rel=1e-9)
    assert op.pressure["lf2_return"] > 0


def test_the_return_accumulators_are_in_the_circuit():
    lab = load_lab("seed_baseline_return_lines")
    assert {a.name for a in lab.circuit_accumulators} >= {"acc_lf1_return", "acc_lf2_return"}
    # without return lines (the seed baseline) they have nothing to act on
    assert not {a.name for a in load_lab("seed_baseline").circuit_accumulators} & {"acc_lf1_return"}


def test_released_air_keeps_the_return_line_above_vacuum():
    """Starting the 10 Hz sine from rest slams the return column: without air release the model's
    return pressure falls tens of bar below vacuum; with it, no lower than about vacuum."""
    lab = load_lab("seed_baseline_return_lines")
    dry = simulate(with_params(lab, {"fluid.air_release_fraction": 0.0}), 1.0)
    wet = simulate(lab, 1.0)
    def low(r):
        return min(r.signals[f"{n}.pressure"].min() for n in ("lf1_return", "lf2_return", "wall_return"))

    assert low(dry) < -10 * BAR
    assert -1.2 * BAR < low(wet) < 0.0              # vacuum is -1.013 bar gauge
    assert any("released air" in w for w in wet.warnings)
    # the supply side hardly notices: LF2's pressure within 1 % either way
    assert wet.signals["lf2.pressure"].min() == pytest.approx(dry.signals["lf2.pressure"].min(), rel=0.01)


def _doc() -> dict:
    return tomllib.loads(example_path("seed_baseline_return_lines").read_text())


@pytest.mark.parametrize("change, field", [
    (lambda d: d["loadframe"][0].update(return_node="lf1"), "loadframe.lf1.return_node"),
    (lambda d: d["loadframe"][0].update(return_node="tank"), "loadframe.lf1.return_node"),
    (lambda d: d["line"].remove(next(ln for ln in d["line"] if ln["name"] == "return_hose")),
     "loadframe.lf1.return_node"),
    (lambda d: next(ln for ln in d["line"] if ln["name"] == "return_hose").update(to="hpu"), "loadframe"),
])
def test_bad_return_sides_are_named(change, field):
    doc = copy.deepcopy(_doc())
    change(doc)
    with pytest.raises(LabError) as err:
        lab_from_dict(doc)
    assert err.value.field == field, str(err.value)


@pytest.mark.parametrize("lap", [0.0, 0.02])
@pytest.mark.parametrize("u", [-0.4, 0.0, 0.002, 0.025, 0.3])
def test_valve_return_jacobian_is_the_derivative_of_valve_flows(u, lap):
    import numpy as np

    from linhydro.components.loadframe import VALVE_P_CR, opening, valve_flows, valve_return_jacobian
    from linhydro.components.orifice import orifice_flow

    k, d = 5.1e-7, 0.005
    z0 = np.array([u, 2.0e7, 1.1e7, 0.9e7, 3e5])          # u, ps, pa, pb, pt (a return line at 3 bar)
    J = valve_return_jacobian(u, z0[1], z0[4], z0[2], z0[3], k, VALVE_P_CR, d, lap)

    def f(z):
        qa, qb, _, qr = valve_flows(z[0], z[1], z[4], z[2], z[3], k, VALVE_P_CR, d, lap)
        q_bt = k * opening(z[0], d, lap) * orifice_flow(z[3] - z[4], 1.0, VALVE_P_CR)
        return np.array([qa, qb, qr, q_bt])

    for c, h in enumerate((1e-7, 1.0, 1.0, 1.0, 1.0)):
        e = np.zeros(5)
        e[c] = h
        num = (f(z0 + e) - f(z0 - e)) / (2 * h)
        assert np.allclose(J[:, c], num, rtol=1e-5, atol=1e-12 * abs(J).max()), c
