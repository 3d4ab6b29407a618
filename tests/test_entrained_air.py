"""Entrained air: a pressure-dependent effective bulk modulus, in both models."""

import math
import tomllib
from dataclasses import replace

import numpy as np
import pytest

from linhydro.analysis import analyze
from linhydro.errors import LabError
from linhydro.fluid import P_ATM, Fluid
from linhydro.lab import example_path, lab_from_dict, load_lab

BETA, X0, N = 1.5e9, 0.01, 1.4


def _mixture_volume(p_abs):
    # an independent model: the liquid at its own modulus, the bubbles polytropic from atmospheric
    v_liquid = (1 - X0) * np.exp(-(p_abs - P_ATM) / BETA)
    v_gas = X0 * (P_ATM / p_abs) ** (1 / N)
    return v_liquid + v_gas


@pytest.mark.parametrize("p_gauge", [0.0, 5e5, 5e6, 1e7, 2e7])
def test_compressibility_is_the_mixtures_volume_change(p_gauge):
    # kappa = -(1/V) dV/dP of the bubbly mixture, by central differences.  The closed form keeps
    # the liquid's volume at (1 - x0): it differs from the exact mixture by the liquid's own
    # compression, P / beta (1.3 % at 200 bar), in the gas share's weighting only.
    fl = Fluid(880.0, BETA, 46e-6, entrained_air=X0, entrained_air_exponent=N)
    p = p_gauge + P_ATM
    h = 1e-4 * p
    kappa = -(_mixture_volume(p + h) - _mixture_volume(p - h)) / (2 * h) / _mixture_volume(p)
    assert fl.compressibility(p_gauge) == pytest.approx(kappa, rel=1.5 * p / BETA + 1e-6)
    assert Fluid(880.0, BETA, 46e-6).compressibility(p_gauge) == 1 / BETA


def test_air_matters_where_the_pressure_is_low():
    # 1 % of air at atmospheric: at the supply (200 bar) the oil loses ~1 % of its modulus, in the
    # chambers at half of it ~3 %, near the tank it is mostly air: (x0 / (n P_atm))^-1 = 14 MPa
    fl = Fluid(880.0, 1.207e9, 46e-6, entrained_air=0.01)
    assert fl.bulk_modulus_at(2e7) / 1.207e9 == pytest.approx(0.99, abs=0.003)
    assert fl.bulk_modulus_at(1e7) / 1.207e9 == pytest.approx(0.97, abs=0.005)
    assert fl.bulk_modulus_at(0.0) == pytest.approx(1 / (0.99 / 1.207e9 + 0.01 / (1.4 * P_ATM)), rel=1e-12)


def test_the_linear_model_takes_each_part_at_its_own_pressure():
    # A line's wave speed from the modulus at its mean pressure; a chamber's compliance at its own
    lab = load_lab("seed_baseline")
    airy = lab.replace(fluid=replace(lab.fluid, entrained_air=0.01))
    res, plain = analyze(airy), analyze(lab)
    for a, b, ln in zip(res["resonances"]["lines"], plain["resonances"]["lines"], lab.lines, strict=True):
        p = 0.5 * sum(res["operating_point"]["pressure"][n] for n in ln.ports)
        expect = math.sqrt(airy.fluid.bulk_modulus_at(p) / lab.fluid.bulk_modulus)
        assert a["wave_speed"] / b["wave_speed"] == pytest.approx(expect, rel=1e-9)
        assert 0.99 < expect < 0.997


def test_too_much_air_is_refused_with_its_field():
    doc = tomllib.loads(example_path("seed_baseline").read_text())
    doc["fluid"]["entrained_air"] = 0.5
    with pytest.raises(LabError) as err:
        lab_from_dict(doc)
    assert err.value.field == "fluid.entrained_air" and "0.2" in str(err.value)
