"""Network assembly: the two realisations agree, filters behave like their closed forms,
every port is passive, and mutated lab files fail only with the tool's own error."""

import copy
import math
import tomllib

import numpy as np
from conftest import SEGMENTS
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from linhydro.errors import LabError
from linhydro.filters import find_filters, ladder_response
from linhydro.lab import example_path, lab_from_dict
from linhydro.network import Network

F = np.array([0.5, 3.0, 20.0, 75.0])


def test_state_space_equals_nodal_response(baseline):
    net = Network(baseline, model="lumped", segments=SEGMENTS)
    ss = net.state_space()
    for src, dst in (("lf2.flow", "lf2.pressure"), ("lf1.command", "lf2.error"), ("lf2.flow", "hpu.flow")):
        h_nodal = net.response(F, [src], [dst])[0, 0]
        obj, qty = src.split(".")
        sig_in = f"{net.node_of(obj)}:flow" if qty == "flow" else f"{obj}:{qty}"
        sub = ss[dst.replace(".", ":"), sig_in]
        h_ss = np.array([complex(sub(2j * math.pi * f)) for f in F])
        assert np.allclose(h_nodal, h_ss, rtol=1e-8), (src, dst)


def test_lumped_network_is_stable(baseline):
    ss = Network(baseline, model="lumped", segments=SEGMENTS).state_space()
    ev = np.linalg.eigvals(ss.A)
    assert np.all(ev.real < 0)


def test_null_leakage_decides_the_sealed_chamber_pole(baseline):
    # LF1 holds still.  A perfectly critically lapped valve seals both chambers, conserving their
    # common-mode pressure: a pole at the origin.  The null opening delta leaks each chamber to
    # supply and tank through two lands of conductance k (delta/2) / (2 sqrt(dp)): the pole moves
    # to -(4 G) / C_chamber with G that conductance and C = V_half / beta.
    from dataclasses import replace

    lf1 = baseline.loadframe("lf1")
    dp = baseline.pump.set_pressure / 2
    g = lf1.k_land * (lf1.valve_null_opening / 2) / (2 * np.sqrt(dp))
    c = lf1.piston_area * lf1.stroke / 2 / baseline.fluid.bulk_modulus
    expected = -2 * g / c             # two lands per chamber
    ev = np.linalg.eigvals(Network(baseline, model="lumped", segments=SEGMENTS).state_space().A)
    assert np.min(np.abs(ev - expected)) < 0.02 * abs(expected)
    sealed = baseline.replace(loadframes=(replace(lf1, valve_null_opening=1e-9), baseline.loadframes[1]))
    ev0 = np.linalg.eigvals(Network(sealed, model="lumped", segments=SEGMENTS).state_space().A)
    assert np.min(np.abs(ev0)) < 1e-4 * abs(expected)


def test_rc_filter_in_the_network_follows_the_ladder(rc_lab):
    # Feed the filter from an ideal pressure at its tap: the lab's own response from the tap's
    # pressure to the loadframe node's pressure is p_lf/p_tap = Z_lf,tap / Z_tap,tap.
    net = Network(rc_lab, segments=SEGMENTS)
    flt = next(f for f in find_filters(rc_lab) if f.loadframe == "lf1")
    r = flt.stages[0].orifice.resistance(net.ctx)
    c = sum(a.capacitance(net.ctx) for a in flt.stages[0].accumulators)
    f = np.array([0.05, 0.3, 1.0, 3.0])
    z = net.response(f, ["tap1.flow"], ["tap1.pressure", "lf1.pressure"])
    h_net = z[1, 0] / z[0, 0]
    h_rc = ladder_response([r], [c], f)
    # the loadframe (admittance ~ Kc + PID path) loads the accumulator slightly: allow 2 %
    assert np.allclose(np.abs(h_net), np.abs(h_rc), rtol=0.02)


def test_distributed_and_lumped_agree_at_low_frequency(baseline):
    # As s -> 0 the exact laminar line tends to R_HP + s (4/3) rho L / A (the Poiseuille profile's
    # inertance is 4/3 of the plug-flow value the seed's lumped Eq. 2.2.4 uses), so the resistive
    # parts agree and the reactive parts differ by at most the line's inertance share.
    f = np.array([0.005, 0.01])
    d = Network(baseline, model="distributed", segments=SEGMENTS).impedance("lf2", f)
    lu = Network(baseline, model="lumped", segments=SEGMENTS).impedance("lf2", f)
    assert np.allclose(d.real, lu.real, rtol=1e-3)
    assert np.all(np.abs(d.imag - lu.imag) <= np.abs(lu.imag) / 3 + 1e-6 * np.abs(lu))
    assert np.allclose(np.abs(d), np.abs(lu), rtol=0.01)


# ---- property tests --------------------------------------------------------------------------
def _base():
    return tomllib.loads(example_path("seed_baseline").read_text())


@st.composite
def random_labs(draw):
    d = _base()
    d["analysis"]["max_frequency"] = "100 Hz"
    n_lf = draw(st.integers(1, 4))
    lines, lfs, accs = [], [], []
    nodes = ["hpu"]
    for i in range(n_lf):
        parent = draw(st.sampled_from(nodes))
        node = f"n{i}"
        lines.append({"name": f"l{i}", "from": parent, "to": node,
                      "length": f"{draw(st.floats(0.5, 20)):.3f} m",
                      "inner_diameter": f"{draw(st.floats(10, 40)):.2f} mm"})
        nodes.append(node)
        lf = copy.deepcopy(d["loadframe"][1])
        lf.update(name=f"lf{i}", node=node,
                  piston_area=f"{draw(st.floats(1e-3, 8e-3)):.5f} m^2",
                  viscous_friction=f"{draw(st.floats(500, 5000)):.0f} N*s/m")
        lf["command"] = {"kind": "sine", "amplitude": f"{draw(st.floats(0.5, 5)):.2f} mm",
                         "frequency": f"{draw(st.floats(0.5, 8)):.2f} Hz"}
        lfs.append(lf)
        if draw(st.booleans()):
            accs.append({"name": f"a{i}", "node": node, "volume": f"{draw(st.floats(0.1, 3)):.2f} gal",
                         "precharge": f"{draw(st.floats(300, 2500)):.0f} psi"})
    d["line"], d["loadframe"], d["accumulator"] = lines, lfs, accs
    d.pop("choice", None)
    return lab_from_dict(d)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_labs())
def test_every_port_is_passive(lab):
    net = Network(lab, segments={ln.name: 4 for ln in lab.lines})
    f = np.logspace(-1, 2, 40)
    for node in net.nodes:
        z = net.impedance(node, f)
        # Re Z >= 0 at every frequency; a tiny negative from round-off allowed
        assert np.all(z.real >= -1e-9 * np.abs(z)), node


_MUTATIONS = st.one_of(
    st.integers(-5, 5), st.floats(allow_nan=True, allow_infinity=True), st.booleans(), st.none(),
    st.text(max_size=12), st.sampled_from(["-3 m", "0 psi", "5 gpm", "1e400 Pa", "abc m", "3 psi/s",
                                           "hose", "", "lf1", "hpu"]),
    st.lists(st.integers(), max_size=2), st.dictionaries(st.text(max_size=4), st.integers(), max_size=2),
)


def _paths(doc, prefix=()):
    if isinstance(doc, dict):
        for k, v in doc.items():
            yield prefix + (k,)
            yield from _paths(v, prefix + (k,))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            yield prefix + (i,)
            yield from _paths(v, prefix + (i,))


_ALL_PATHS = list(_paths(_base()))


@settings(max_examples=200, deadline=None)
@given(st.sampled_from(_ALL_PATHS), _MUTATIONS, st.booleans())
def test_mutated_lab_files_fail_only_with_lab_error(path, value, delete):
    d = _base()
    target = d
    for k in path[:-1]:
        target = target[k]
    if delete:
        del target[path[-1]]
    else:
        target[path[-1]] = value
    try:
        lab_from_dict(d)
    except LabError as exc:
        assert str(exc)          # a sentence, never empty


def test_frequencies_in_hz_say_so_and_the_frd_is_in_rad_per_s():
    import numpy as np

    from linhydro.lab import load_lab
    from linhydro.network import Network

    net = Network(load_lab("seed_baseline"))
    f = np.array([1.0, 5.0, 20.0])
    h = net.response(freqs_hz=f, inputs=["lf1.command"], outputs=["lf2.error"])[0, 0]
    frd = net.frd_hz("lf1.command", "lf2.error", freqs_hz=f)
    np.testing.assert_allclose(frd.omega, 2 * np.pi * f)
    np.testing.assert_allclose(frd.fresp[0, 0], h)
    assert frd.input_labels == ["lf1:command"] and frd.output_labels == ["lf2:error"]
