"""Frequency-dependent (unsteady) line friction: Zielke's laminar weighting function in Trikha's
three-exponential form (linhydro.lines), against the exact dissipative laminar line."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

from linhydro import lines as pipeline
from linhydro.errors import LabError
from linhydro.lab import example_path, lab_from_dict

D, RHO, NU = 0.0254, 880.0, 46e-6       # the seed's 1 in hardline and ISO VG 46 oil
R = D / 2
A = math.pi * R * R


def _omega(wn):
    """Angular frequency [rad/s] at the dimensionless frequency omega r^2 / nu."""
    return np.asarray(wn, dtype=float) * NU / R**2


def test_trikha_impedance_follows_the_exact_laminar_line():
    # Womersley's exact series impedance against the three-exponential one: within 2.5 % in
    # magnitude over six decades of omega r^2 / nu (0.1 .. 1e5: 5 mHz .. 4.5 kHz here), and its
    # dissipation (the real part, which damps the line's resonances) within 30 % up to 1e4, where
    # steady (Hagen-Poiseuille) friction gives 5 % of it
    wn = np.logspace(-1, 5, 61)
    s = 1j * _omega(wn)
    exact = pipeline.series_impedance_dissipative(s, D, RHO, NU)
    trikha = pipeline.series_impedance_unsteady(s, D, RHO, NU)
    steady = pipeline.series_impedance_unsteady(s, D, RHO, NU, weight=0.0)
    assert np.max(np.abs(np.abs(trikha / exact) - 1)) < 0.025
    band = wn <= 1e4
    ratio = trikha.real[band] / exact.real[band]
    assert 0.7 < ratio.min() and ratio.max() < 1.3
    assert steady.real[wn == 1e4][0] / exact.real[wn == 1e4][0] < 0.06
    # steady friction is Hagen-Poiseuille exactly
    np.testing.assert_allclose(steady.real, 128 * RHO * NU / (math.pi * D**4), rtol=1e-12)


def test_low_frequency_limit_is_four_thirds_of_the_plug_inertance():
    # the weighting function's exponentials add (r^2/2nu) sum m_i/n_i of the viscous resistance
    # as inertance: 1/3 of rho/A, the laminar profile's 4/3 (the exact line's limit too)
    w = _omega(1e-3)
    z = pipeline.series_impedance_unsteady(1j * w, D, RHO, NU)
    assert z.imag / (w * RHO / A) == pytest.approx(4 / 3, rel=1e-3)
    assert z.real == pytest.approx(128 * RHO * NU / (math.pi * D**4), rel=1e-6)


def test_lumped_line_with_unsteady_friction_is_the_series_impedance():
    # one segment of the lumped line: its port admittance (the capacitance sits at the ports,
    # outside it) is the series branch alone, 1 / (l Z(s)) -- the state-space line built from
    # unsteady_friction_drop and Trikha's constants against the impedance in closed form
    seg = 0.05
    port = pipeline.lumped_line(seg, D, RHO, NU, 1.5e9, 1, unsteady=1.0)
    for wn in (3.0, 30.0, 300.0, 3000.0):
        s = 1j * _omega(wn)
        g = port.C @ np.linalg.solve(s * np.eye(port.A.shape[0]) - port.A, port.B) + port.D
        z = pipeline.series_impedance_unsteady(s, D, RHO, NU)
        assert g[0, 0] == pytest.approx(1.0 / (seg * z), rel=1e-9)
        assert g[0, 1] == pytest.approx(-1.0 / (seg * z), rel=1e-9)


def test_unsteady_friction_damps_the_lines_resonance_as_the_exact_line_does():
    # a 6.5 m line driven by a flow at one end, its far end held at a constant pressure (a
    # regulated supply): its input impedance peaks at the quarter-wave resonance, and that peak is
    # set by the line's dissipation there.  Twenty segments with steady friction overshoot the
    # exact line's peak several-fold; with the unsteady terms they come within 15 %.
    length, n, beta = 6.5, 20, 1.5e9
    c = math.sqrt(beta / RHO)
    f = np.linspace(0.8, 1.2, 401) * c / (4 * length)
    s = 2j * np.pi * f
    z_exact = pipeline.series_impedance_dissipative(s, D, RHO, NU)
    y = pipeline.shunt_admittance(s, D, beta)
    adm = pipeline.abcd_to_admittance(pipeline.abcd(s, length, z_exact, y))
    exact = np.abs(1.0 / adm[:, 0, 0]).max()

    def peak(weight):
        port = pipeline.lumped_line(length, D, RHO, NU, beta, n, unsteady=weight)
        eye = np.eye(port.A.shape[0])
        # the near end's own half-segment capacitance sits at its node (port_capacitance)
        return max(abs(1.0 / ((port.C @ np.linalg.solve(sk * eye - port.A, port.B) + port.D)[0, 0]
                              + sk * port.port_capacitance[0])) for sk in s)

    assert peak(1.0) == pytest.approx(exact, rel=0.15)
    assert peak(0.0) > 2.0 * exact


def test_unsteady_friction_is_declared_and_checked():
    doc = tomllib.loads(example_path("seed_baseline").read_text())
    doc["line"][1]["unsteady_friction"] = 1.0
    lab = lab_from_dict(doc, source="with unsteady friction in one line")
    # steady friction (0) unless a line says otherwise, in both models (issue 14 item 3)
    assert lab.lines[1].unsteady_friction == 1.0 and lab.lines[0].unsteady_friction == 0.0
    doc["line"][1]["unsteady_friction"] = -0.5
    with pytest.raises(LabError, match=r"line\..*unsteady_friction"):
        lab_from_dict(doc, source="negative")


@pytest.mark.parametrize("w", [0.0, 0.5, 1.0])
def test_the_distributed_line_reads_the_same_friction_weight_as_the_lumped_one(w):
    # Many short lumped segments converge on the distributed line of the same series impedance:
    # the lumped cascade carries w times Trikha's terms, the distributed line w times the exact
    # laminar line's frequency-dependent rest.  Trikha's form follows the exact one within a few
    # per cent, and 400 segments of a 5 m line resolve its first modes (c/(4L) ~ 60 Hz) to
    # (f/f_seg)^2 ~ 1e-4.  At w = 0 no approximation is left: within 0.5 % at 5-150 Hz, resonances
    # included.  With w > 0, Trikha's terms follow the exact line's magnitude within 2.5 % but its
    # dissipation only within 30 % (test above), so off the resonances the two agree within 5 %
    # (median 1.3 % at w = 0.5, 2.5 % at 1; over 5 % at 12 % and 23 % of the points, all about
    # the peaks) and on the two resonance peaks, whose height goes as 1/damping, within 45 %.
    from linhydro.components.base import LinearContext
    from linhydro.components.line import Line
    from linhydro.fluid import Fluid

    fl = Fluid(density=RHO, bulk_modulus=1.5e9, kinematic_viscosity=NU)
    ln = Line(name="l", ports=("a", "b"), kind="hardline", length=5.0, inner_diameter=D, roughness=1.5e-6,
              wall_bulk_modulus=math.inf, unsteady_friction=w)
    ctx = LinearContext(fluid=fl, pressure={}, flow={}, tank_pressure=0.0, line_segments={"l": 400})
    s = 2j * np.pi * np.linspace(5.0, 150.0, 60)
    lumped, dist = ln.lumped_response(s, ctx), ln.distributed_response(s, ctx)
    rel = np.abs(lumped - dist) / np.abs(dist)          # entry by entry, frequency by frequency
    if w == 0:
        assert rel.max() < 0.005
    else:
        assert np.median(rel) < 0.03 and rel.max() < 0.45
        assert np.mean(rel > 0.05) < 0.3        # the frequencies within several Hz of the two peaks
    # and the weight matters: the steady and the laminar line differ by more than that
    if w == 0.0:
        full = Line(**{**ln.__dict__, "unsteady_friction": 1.0}).distributed_response(s, ctx)
        assert np.max(np.abs(full - dist) / np.abs(dist)) > 0.1
