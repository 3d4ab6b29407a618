"""The fixed pump, the relief valve, switching schedules and the tank node: closed forms, the tie
between the static operating point, the nonlinear kernel and the linear network, and bad input."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from linhydro.components.fixed_pump import fixed_pump_flow
from linhydro.components.relief import relief_conductance, relief_flow
from linhydro.errors import LabError
from linhydro.lab import lab_from_dict, load_lab
from linhydro.network import Network
from linhydro.operating import static_operating_point
from nonlinear.kernel import make_kernel
from nonlinear.model import build_plant, initial_state, jacobian, simulate

BAR, LPM = 1e5, 1e-3 / 60


def _rig(**hpu: object) -> dict:
    """Pump -> node p -> relief to tank; an orifice p -> q -> orifice to tank."""
    return {
        "fluid": {"density": "870 kg/m^3", "bulk_modulus": "1.4 GPa", "kinematic_viscosity": "40 cSt"},
        "hpu": {"kind": "fixed", "node": "p", "displacement_flow": "8 l/min", "operating_pressure": "100 bar",
                **hpu},
        "relief_valve": [{"name": "rv", "from": "p", "to": "tank", "setting": "100 bar", "override": "10 bar",
                          "rated_flow": "10 l/min"}],
        "accumulator": [{"name": "acc", "node": "p", "volume": "0.5 L", "precharge": "50 bar"}],
    }


def test_relief_law_closed_forms():
    g, w, ps = 1e-9, 0.5 * BAR, 100 * BAR
    assert relief_flow(0.0, ps, g, w) == 0.0                         # no flow without a drop
    assert relief_flow(0.0, 0.0, g, w) == 0.0                        # nor when set to zero (wide open)
    assert relief_flow(110 * BAR, ps, g, w) == pytest.approx(g * 10 * BAR, rel=1e-12)   # G (dp - p_set)
    assert relief_flow(90 * BAR, ps, g, w) < g * w * 1e-8            # shut 20 widths below its setting
    for dp in (95 * BAR, 100 * BAR, 100.3 * BAR, 104 * BAR):
        h = 1.0
        num = (relief_flow(dp + h, ps, g, w) - relief_flow(dp - h, ps, g, w)) / (2 * h)
        assert relief_conductance(dp, ps, g, w) == pytest.approx(num, rel=1e-6)
    assert relief_conductance(ps, ps, g, w) == pytest.approx(g / 2)


def test_fixed_pump_flow_is_displacement_less_leakage():
    assert fixed_pump_flow(150 * BAR, 8 * LPM, 0.01 * LPM / BAR) == pytest.approx(6.5 * LPM)


def test_static_operating_point_matches_the_closed_form():
    lab = lab_from_dict(_rig(leak_coefficient="0.01 l/min/bar"))
    op = static_operating_point(lab)
    # Q_d - G_l p = G_r (p - p_set)  ->  p = (Q_d + G_r p_set) / (G_r + G_l)
    g_r, g_l = 10 * LPM / (10 * BAR), 0.01 * LPM / BAR
    p = (8 * LPM + g_r * 100 * BAR) / (g_r + g_l)
    # the smooth cracking adds w e^-x to the drop: 0.5 bar e^-13.9, 5e-9 of p
    assert op.pressure["p"] == pytest.approx(p, rel=1e-7)
    assert op.flow["rv"] == pytest.approx(8 * LPM - g_l * p, rel=1e-7)


def test_kernel_rests_at_the_static_operating_point():
    """The same laws in both: every node's rate vanishes at the static solution (ZeMA rig, t = 0)."""
    lab = load_lab("zema_rig")
    plant = build_plant(lab)
    y = initial_state(plant)
    dy = np.empty_like(y)
    rhs, _ = make_kernel(True)
    rhs(0.0, y, dy, np.zeros(plant.n_aux), *plant.arrays)
    for name, i in plant.named_nodes.items():
        # a rate below 1 Pa/s against pressures of 1e7 Pa
        assert abs(dy[i]) < 1.0, name
    assert dy[plant.tank_node] == 0.0


def test_linear_network_is_the_kernel_linearised():
    """Node dynamics of the ZeMA rig at t = analysis.time: kernel Jacobian poles = the linear network's."""
    lab = load_lab("zema_rig")
    t = lab.analysis.time
    op = static_operating_point(lab, t)
    plant = build_plant(lab)
    y = np.zeros(plant.n_states)
    for n, i in plant.named_nodes.items():
        y[i] = op.pressure[n]
    J = jacobian(plant, y, t=t, eps=1e-6)
    nodes = list(plant.named_nodes.values())
    ev_kernel = np.sort(np.linalg.eigvals(J[np.ix_(nodes, nodes)]).real)
    ev_linear = np.sort(np.linalg.eigvals(Network(lab, "lumped").state_space().A).real)
    assert ev_kernel == pytest.approx(ev_linear, rel=1e-3)


def test_switching_valve_and_schedule_in_the_simulation():
    """Rig: V10 shut from 0.06 s: the flow through it stops and the pump charges the accumulator."""
    lab = load_lab("zema_rig")
    r = simulate(lab, 1.5, sample_rate=200.0)
    q = r.signals["v10.flow"]
    assert q[0] == pytest.approx(static_operating_point(lab, 0.0).flow["v10"], rel=1e-6)
    assert np.max(np.abs(q[r.t > 0.2])) < 1e-3 * q[0]
    p1 = r.signals["ps1.pressure"]
    # with nowhere else to go, the accumulator fills: PS1 rises until the safety valve takes the flow
    assert p1[np.searchsorted(r.t, 0.5)] > p1[0] + 10 * BAR
    safety = lab.component("safety")
    assert p1[-1] == pytest.approx(safety.setting + safety.override * q[0] / safety.rated_flow, abs=2 * BAR)


@pytest.mark.parametrize("change, field", [
    (lambda d: d["relief_valve"][0].pop("setting"), "relief_valve.rv.setting"),
    (lambda d: d["relief_valve"][0].update(setting=[["1 s", "100 bar"], ["0.5 s", "90 bar"]]),
     "relief_valve.rv.setting[1]"),
    (lambda d: d["relief_valve"][0].update(setting=[["1 s", "100 bar", "x"]]), "relief_valve.rv.setting[0]"),
    (lambda d: d["relief_valve"][0].update(setting=[["1 s", "100 m"]]), "relief_valve.rv.setting[0]"),
    (lambda d: d.pop("relief_valve"), "loadframe"),            # nothing takes the flow
    (lambda d: d["hpu"].update(kind="variable"), "hpu.kind"),
    (lambda d: d["hpu"].update(node="tank"), "hpu.node"),
    (lambda d: d["accumulator"][0].update(node="tank"), "accumulator.acc.node"),
    (lambda d: d["hpu"].update(displacement_flow="8 bar"), "hpu.displacement_flow"),
])
def test_bad_rig_input_is_named(change, field):
    doc = copy.deepcopy(_rig())
    change(doc)
    with pytest.raises(LabError) as err:
        lab_from_dict(doc)
    assert err.value.field.startswith(field), str(err.value)


def test_orifice_opening_schedule_is_bounded():
    doc = _rig()
    doc["orifice"] = [{"name": "v", "from": "p", "to": "tank", "diameter": "2 mm",
                       "opening": [["0 s", 1], ["1 s", 1.5]]}]
    with pytest.raises(LabError) as err:
        lab_from_dict(doc)
    assert "orifice.v.opening" in err.value.field


@pytest.mark.parametrize("args, words", [
    (["report", "zema_rig", "-o", "{tmp}/rep"], "has no loadframes"),
    (["design", "zema_rig", "--target", "lf2 error < 1 %"], "the lab has no loadframes"),
    (["check", "zema_rig"], "runs a precise command"),
])
def test_loadframe_commands_on_a_rig_without_loadframes_say_so(tmp_path, args, words):
    import subprocess
    import sys

    run = subprocess.run([sys.executable, "-m", "linhydro.cli", *[a.format(tmp=tmp_path) for a in args]],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 2
    assert words in run.stderr + run.stdout
    assert "Traceback" not in run.stderr


def test_analyze_a_fixed_pump_rig():
    from linhydro.analysis import analyze

    res = analyze(load_lab("zema_rig"))
    assert res["margins"] == []                  # a fixed pump has no pressure loop
    rv = {c["name"]: c for c in res["components"] if c["type"] == "relief_valve"}
    assert set(rv) == {"safety", "v10_check", "v11"}
    # at t = 15 s V11 passes the pump's flow, the shut safety valve nothing
    assert rv["v11"]["flow"] == pytest.approx(res["operating_point"]["flow"]["v10"], rel=1e-6)
    assert rv["safety"]["flow"] < 1e-9
