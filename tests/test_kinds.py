"""Each registered component kind: its nonlinear rates, linearised, are its linear port.

Generated over the registry (:data:`linhydro.components.registry.KINDS`): a kind without a
sample here fails, so a new kind cannot skip the tie.  The samples are written from datasheet
figures (not copied from the examples) and switch on every optional term a kind has -- the D
terms of both controllers among them (the class of bug where a gain acted in one model only).

For each sample, at rest at an operating point: the kind's rates function (the very function the
kernel compiles in) is differentiated numerically in its ports' pressures and its states, its
joints (a line's interior nodes) closed with the network's node equation; the port admittance
``C (sI - A)^-1 B + D + s C_port`` and the outputs both models name must equal its
``linear()`` port's at every frequency.  Central differences of relative step 1e-6 leave ~1e-9
relative error on smooth laws; 1e-6 is the tolerance.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import root

from linhydro.components import TANK, Accumulator, FixedPump, Line, Loadframe, Orifice, Pump, ReliefValve, Volume
from linhydro.components.base import LinearContext, NonlinearContext, fluid_row
from linhydro.components.check_valve import CheckValve
from linhydro.components.manifold import Manifold
from linhydro.components.registry import KINDS
from linhydro.fluid import Fluid, entrained_air_excess
from nonlinear.kernel import node_rates

FLUID = Fluid(bulk_modulus=1.5e9, density=870.0, kinematic_viscosity=32e-6, air_release_fraction=0.0,
              entrained_air=0.002, entrained_air_exponent=1.0)
P_SET = 20.7e6          # 3000 psi
P_TANK = 2e5


def _pump():
    return Pump.from_table({"node": "s", "set_pressure": "3000 psi", "max_flow": "70 gpm", "leakage": "0.4 gpm",
                            "kp": "6e-10 m^3/(s*Pa)", "ki": "1.5e-8 m^3/(s^2*Pa)", "kd": "2e-12 m^3/Pa",
                            "derivative_time_constant": "2 ms", "response_time": "25 ms",
                            "compensator_delay": "3 ms"})


def _fixed_pump():
    return FixedPump.from_table({"kind": "fixed", "node": "s", "displacement_flow": "20 gpm",
                                 "leak_coefficient": "0.02 l/min/bar", "operating_pressure": "2500 psi"})


def _line():
    return Line.from_table("hose", {"from": "s", "to": "b", "kind": "hose", "length": "6 m",
                                    "inner_diameter": "3/4 in", "wall_bulk_modulus": "0.9 GPa",
                                    "unsteady_friction": 1.0}, "line[0]")


def _orifice():
    return Orifice.from_table("r1", {"from": "s", "to": "b", "diameter": "2.5 mm"}, "orifice[0]")


def _relief():
    return ReliefValve.from_table("rv", {"from": "s", "to": "tank", "setting": "3200 psi", "override": "150 psi",
                                         "rated_flow": "40 gpm"}, "relief_valve[0]")


def _check_valve():
    # cracking set so the sample's drop (s -> r, 19.2 MPa) sits mid-lift (u = 0.47): every term acts
    return CheckValve.from_table("cv", {"from": "s", "to": "r", "cracking_pressure": "2500 psi",
                                        "full_open_rise": "600 psi", "diameter": "1/2 in",
                                        "leakage": "1e-12 m^3/(s*Pa)"}, "check_valve[0]")


def _manifold():
    # caught mid-ramp (the low/high valve half way, as at t_switch + ramp/2) with the outlet r inside the
    # regulation band: the main stage, the pilot and the setting's ride on the supply all act
    from dataclasses import replace

    m = Manifold.from_table("hsm", {"from": "s", "to": "r", "diameter": "1/2 in", "low_pressure": "232 psi",
                                    "regulation_band": "75 psi", "pilot_flow": "0.13 gpm", "ramp_time": "1 s"},
                            "manifold[0]")
    # the low/high valve's position chosen so the setting p_s = (1 - w) p_low + w (p_in + b) sits 0.4 of
    # the band above r (u = 0.4); the on/off valve 90 % open
    b, p_low, p_in, p_out = m.regulation_band, m.low_pressure, P_SET, PRESSURE["r"]
    w_hi = (p_out + 0.4 * b - p_low) / (p_in + b - p_low)
    return replace(m, high=w_hi, on=0.9)


def _accumulator():
    return Accumulator.from_table("acc", {"node": "s", "volume": "1 gal", "precharge": "1200 psi",
                                          "polytropic_exponent": 1.3, "port_volume": "0.1 L"}, "accumulator[0]")


def _volume():
    return Volume.from_table("s", {"volume": "0.3 L"}, "node[0]")


def _loadframe():
    return Loadframe.from_table("lfA", {"node": "s", "return_node": "r", "piston_area": "9.0 in^2",
                                        "rod_mass": "25 kg", "stroke": "6 in", "dead_volume": "0.15 L",
                                        "viscous_friction": "2000 N*s/m", "leakage_coefficient": "1e-13 m^3/(s*Pa)",
                                        "valve_rated_flow": "15 gpm", "valve_rated_pressure_drop": "1000 psi",
                                        "valve_null_opening": 0.01, "valve_bandwidth": "120 Hz", "kp": "150 1/m",
                                        "ki": "20 1/(m*s)", "kd": "0.4 s/m", "derivative_time_constant": "1.5 ms",
                                        "coulomb_friction": "200 N", "specimen_stiffness": "2e6 N/m",
                                        "supply_compensation_limit": 2.0, "supply_compensation_drop": "2500 psi",
                                        "supply_transducer_time_constant": "2 ms",
                                        "dp_feedback_gain": "2e-7 1/Pa", "dp_feedback_time_constant": "50 ms",
                                        "command": {"kind": "hold"}}, "loadframe[0]")


def _thermal_accumulator():
    # the gas heat transfer option: tau = 0.3 s puts the lowest frequency (0.3 Hz) at omega gamma tau
    # = 0.8, mid-way from isothermal to adiabatic, where the gas's heat exchange (its state) matters most
    return Accumulator.from_table("acc", {"node": "s", "volume": "1 gal", "precharge": "1200 psi",
                                          "thermal_time_constant": "0.3 s", "port_volume": "0.1 L"}, "accumulator[0]")


SAMPLES = {Pump: _pump, FixedPump: _fixed_pump, Line: _line, Orifice: _orifice, ReliefValve: _relief,
           Accumulator: _accumulator, Volume: _volume, Loadframe: _loadframe}
SAMPLES[CheckValve] = _check_valve
SAMPLES[Manifold] = _manifold
PRESSURE = {"s": P_SET, "b": P_SET, "r": 1.5e6, TANK: P_TANK}
SEGMENTS = 3


def _contexts(comp):
    lin = LinearContext(FLUID, PRESSURE, {}, tank_pressure=P_TANK, supply_flow="exact",
                        line_segments={comp.name: SEGMENTS}, velocity={comp.name: 0.0})
    nl = NonlinearContext(FLUID, P_TANK, P_SET, 4e-3, {comp.name: SEGMENTS}, lambda t, v: (0, 0))
    return lin, nl


class _Local:
    """One component's rates as a small system: x = [its states, its joints' pressures], u = port pressures."""

    def __init__(self, kind, comp):
        self.kind, self.comp = kind, comp
        _, ctx = _contexts(comp)
        self.form = f = comp.nonlinear(ctx)
        self.ports = [p for p in f.ports if p and p not in f.interior]
        self.nodes = self.ports + list(f.interior)
        self.index = {n: i for i, n in enumerate(self.nodes)}
        self.c_oil = np.zeros(len(self.nodes))
        self.vol = np.zeros(len(self.nodes))
        for node, v, c in f.volumes:
            self.c_oil[self.index[node]] += c
            self.vol[self.index[node]] += v
        self.node_idx = np.array([self.index[p] if p else -1 for p in f.ports], dtype=np.int64)
        self.ns = len(f.states)
        self.fluid = np.array(fluid_row(FLUID, P_TANK))

    def evaluate(self, p_nodes, states):
        """(state rates, flow from each node into the component, compliance it adds at each node, outputs)."""
        nn = len(self.nodes)
        y = np.concatenate([p_nodes, states])
        dy = np.zeros(y.size)
        qin = np.zeros(nn)
        cap = np.zeros(nn)
        aux = np.zeros(max(len(self.form.outputs), 1))
        if self.kind.rates is not None:
            self.kind.rates(0.0, np.array(self.form.row, dtype=float), self.node_idx, y, nn, dy, qin, cap, aux, 0,
                            self.fluid, np.zeros(1), np.zeros(1))
        return dy[nn:], -qin, cap, aux[:len(self.form.outputs)]

    def f(self, x, u):
        """[state rates, joint pressures' rates], [port flows into it], [outputs].

        The joints are closed with the network's own node equation (:func:`nonlinear.kernel.node_rates`).
        """
        npt = len(self.ports)
        p = np.concatenate([u, x[self.ns:]])
        ds, q_into, cap, out = self.evaluate(p, x[:self.ns])
        dp = np.zeros(p.size)
        c = self.c_oil + cap
        c[:npt] = 1.0           # the ports' pressures are inputs here: their rates are not read
        node_rates(p, dp, -q_into, c, self.vol, self.fluid, -1)
        return np.concatenate([ds, dp[npt:]]), q_into[:npt], out

    def port_capacitance(self, u, x):
        """The compliance the component leaves at its ports: its oil (with its entrained air) and its own."""
        npt = len(self.ports)
        p = np.concatenate([u, x[self.ns:]])
        cap = self.evaluate(p, x[:self.ns])[2]
        air = np.array([entrained_air_excess(pk, FLUID.bulk_modulus, FLUID.entrained_air,
                                             FLUID.entrained_air_exponent) for pk in p])
        return (self.c_oil + cap + self.vol * air)[:npt]

    def rest(self):
        """The operating state at the ports' pressures: its own initial state, refined to a root."""
        u = np.array([PRESSURE[p] for p in self.ports])
        p_all = {**PRESSURE, **{j: PRESSURE[self.ports[0]] for j in self.form.interior}}
        init = getattr(self.comp, "nonlinear_initial", None)
        s0 = np.array(init(self.form, p_all, 0.0) if init and self.ns else np.zeros(self.ns), dtype=float)
        x0 = np.concatenate([s0, [p_all[j] for j in self.form.interior]])
        if x0.size:
            scale = np.maximum(np.abs(x0), 1e-6)
            sol = root(lambda z: self.f(z * scale, u)[0] * scale.max() / scale, x0 / scale, method="hybr",
                       tol=1e-14)
            x0 = sol.x * scale
        return x0, u

    def linearise(self):
        """(A, B, C, D, C_port, output rows C_o, D_o) by central differences about :meth:`rest`."""
        x0, u0 = self.rest()
        f0, q0, o0 = self.f(x0, u0)

        def jac(fun, z0, other, first):
            # Richardson's extrapolation of central differences at h and 2h (error O(h^4)); pressure
            # steps of 1e-8 of the pressure (0.2 Pa), inside the orifices' ~30 Pa laminar blend
            cols = []
            for k in range(z0.size):
                h = (1e-8 if not first or k >= self.ns else 1e-6) * max(abs(z0[k]), 1e-3 if first else 1.0)

                def diff(step, k=k):
                    zp, zm = z0.copy(), z0.copy()
                    zp[k] += step
                    zm[k] -= step
                    fp = np.concatenate(fun(zp, other) if first else fun(other, zp))
                    fm = np.concatenate(fun(zm, other) if first else fun(other, zm))
                    return (fp - fm) / (2 * step)

                cols.append((4 * diff(h) - diff(2 * h)) / 3)
            return np.array(cols).T.reshape(f0.size + q0.size + o0.size, z0.size)

        fx = jac(lambda x, u: self.f(x, u), x0, u0, True)
        fu = jac(lambda x, u: self.f(x, u), u0, x0, False)
        nx, nq = f0.size, q0.size
        cap = self.port_capacitance(u0, x0)
        return (fx[:nx], fu[:nx], fx[nx:nx + nq], fu[nx:nx + nq], cap, fx[nx + nq:], fu[nx + nq:])


def _response(A, B, C, D, s):
    if A.size == 0:
        return np.broadcast_to(D, (s.size, *D.shape)).astype(complex)
    eye = np.eye(A.shape[0])
    return np.array([C @ np.linalg.solve(sk * eye - A, B) + D for sk in s])


FREQS = np.array([0.3, 3.0, 20.0, 150.0, 900.0])


def test_every_registered_kind_has_a_sample():
    missing = [k.cls.__name__ for k in KINDS if k.cls not in SAMPLES]
    assert not missing, f"kinds without a tie sample in tests/test_kinds.py: {missing}"


#: a kind's options that switch on a law of their own, tied as samples of their own
OPTIONS = [(k, _thermal_accumulator, f"{k.cls.__name__}-thermal") for k in KINDS if k.cls is Accumulator]
CASES = [(k, SAMPLES.get(k.cls), k.cls.__name__) for k in KINDS] + OPTIONS


@pytest.mark.parametrize(("kind", "sample"), [c[:2] for c in CASES], ids=[c[2] for c in CASES])
def test_the_linearised_rates_are_the_linear_port(kind, sample):
    comp = sample()
    lin_ctx, _ = _contexts(comp)
    loc = _Local(kind, comp)
    A, B, C, D, cap, Co, Do = loc.linearise()
    lp = comp.linear(lin_ctx)
    npt = len(loc.ports)
    assert lp.nports == npt
    s = 2j * math.pi * FREQS
    m_lin = lp.response(s)
    m_nl = _response(A, B, C, D, s) + np.einsum("k,ij->kij", s, np.diag(cap))
    ref = np.abs(m_lin[:, :npt, :npt]).max()
    assert ref > 0
    assert np.allclose(m_nl, m_lin[:, :npt, :npt], rtol=1e-6, atol=1e-6 * ref), kind.cls.__name__
    for k, name in enumerate(loc.form.outputs):
        if name in lp.outputs:              # an output both models give: its response to the ports' pressures
            row = lp.nports + lp.outputs.index(name)
            o_nl = _response(A, B, Co[k:k + 1], Do[k:k + 1], s)[:, 0, :]
            # a floor of 1e-12 of the output's full range per set pressure: a sensitivity that is zero
            # by symmetry (a centred spool's response to the supply) is compared as zero
            o_ref = np.abs(m_lin[:, row, :npt]).max()
            assert np.allclose(o_nl, m_lin[:, row, :npt], rtol=1e-6, atol=1e-6 * o_ref + 1e-12 / P_SET), (kind, name)


def test_a_loadframes_d_term_acts_in_both_models():
    # The command -> position response of the sample frame (kd = 0.4 s/m, a 1.5 ms filter): the
    # kernel's rates, linearised, against the linear port -- and kd changes it (it did not act
    # in the nonlinear model once).  The command enters as a step's amplitude (the rates read r(t)).
    from linhydro.commands import STEP
    from linhydro.components.loadframe import COL

    comp = _loadframe()
    kind = next(k for k in KINDS if k.cls is Loadframe)
    lin_ctx, _ = _contexts(comp)

    def position_response(c):
        loc = _Local(kind, c)
        x0, u0 = loc.rest()
        row = list(loc.form.row)
        row[COL.command], row[COL.c2] = STEP, -1.0

        def f(amp):
            row[COL.c1] = amp
            loc.form = type(loc.form)(**{**loc.form.__dict__, "row": tuple(row)})
            return loc.f(x0, u0)[0]

        h = 1e-7
        b = (f(h) - f(-h)) / (2 * h)
        row[COL.c1] = 0.0
        loc.form = type(loc.form)(**{**loc.form.__dict__, "row": tuple(row)})
        A = loc.linearise()[0]
        cx = np.zeros(A.shape[0])
        cx[loc.form.states.index("x")] = 1.0
        s = 2j * math.pi * FREQS
        return np.array([cx @ np.linalg.solve(sk * np.eye(A.shape[0]) - A, b) for sk in s])

    lp = comp.linear(lin_ctx)
    s = 2j * math.pi * FREQS
    lin = lp.response(s)[:, lp.nports + lp.outputs.index("position"), lp.nports + lp.inputs.index("command")]
    nl = position_response(comp)
    assert np.allclose(nl, lin, rtol=1e-6, atol=1e-9)
    from dataclasses import replace

    without = position_response(replace(comp, kd=0.0))
    assert np.max(np.abs(without - nl)) > 0.01 * np.max(np.abs(nl))

