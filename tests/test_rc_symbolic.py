"""Symbolic (sympy) RC and 2nd-order RC ladders against linhydro's numeric cutoffs."""

import math

import numpy as np
import pytest
import sympy as sp

from linhydro.filters import cutoff_3db, ladder_response, rolloff


def _symbolic_ladder(n):
    s = sp.symbols("s")
    R = sp.symbols(f"R1:{n + 1}", positive=True)
    C = sp.symbols(f"C1:{n + 1}", positive=True)
    # chain matrices, output open: p_in = T11 p_out
    T = sp.eye(2)
    for r, c in zip(R, C, strict=True):
        T = T * sp.Matrix([[1, r], [0, 1]]) * sp.Matrix([[1, 0], [s * c, 1]])
    return s, R, C, sp.simplify(1 / T[0, 0])


def test_first_order_cutoff_is_eq_3_2_2():
    s, R, C, H = _symbolic_ladder(1)
    assert sp.simplify(H - 1 / (1 + s * R[0] * C[0])) == 0
    r, c = 7.81e9, 1.568e-12
    fc = cutoff_3db(lambda f: ladder_response([r], [c], f))
    assert fc == pytest.approx(1 / (2 * math.pi * r * c), rel=1e-9)   # 12.98 Hz, seed Table 3.3
    assert fc == pytest.approx(12.98, rel=0.01)
    assert rolloff(lambda f: ladder_response([r], [c], f), fc) == pytest.approx(-20, abs=0.05)


def test_second_order_cutoff_from_sympy_not_eq_3_2_6():
    s, R, C, H = _symbolic_ladder(2)
    w = sp.symbols("w", positive=True)
    vals = {R[0]: 7.81e9, R[1]: 7.81e9, C[0]: 7.84e-13, C[1]: 7.84e-13}
    den = sp.expand(sp.denom(sp.together(H)).subs(s, sp.I * w))
    # |H|^2 = 1/2  <=>  |den|^2 = 2 |den(0)|^2
    mag2 = sp.expand(sp.re(den) ** 2 + sp.im(den) ** 2).subs(vals)
    w3 = [float(x) for x in sp.nroots(sp.Poly(mag2 - 2, w)) if abs(sp.im(x)) < 1e-9 and sp.re(x) > 0]
    f3_sym = min(w3) / (2 * math.pi)
    f3_num = cutoff_3db(lambda f: ladder_response([7.81e9] * 2, [7.84e-13] * 2, f))
    assert f3_num == pytest.approx(f3_sym, rel=1e-8)
    # equal stages: w3 RC = 0.3742 (root of x^4 + 7x^2 - 1 = 0), far below Eq. 3.2.6's w RC = 1
    x = math.sqrt((-7 + math.sqrt(53)) / 2)
    assert f3_sym == pytest.approx(x / (2 * math.pi * 7.81e9 * 7.84e-13), rel=1e-8)
    eq326 = 1 / (2 * math.pi * math.sqrt(7.81e9**2 * 7.84e-13**2))
    assert f3_sym < 0.4 * eq326
    assert rolloff(lambda f: ladder_response([7.81e9] * 2, [7.84e-13] * 2, f), f3_num) == pytest.approx(-40, abs=0.2)


def test_ladder_matches_symbolic_expression_pointwise():
    s, R, C, H = _symbolic_ladder(3)
    vals = {R[0]: 1e9, R[1]: 3e9, R[2]: 2e9, C[0]: 1e-12, C[1]: 4e-12, C[2]: 2e-12}
    Hn = sp.lambdify(s, H.subs(vals), "numpy")
    f = np.array([0.3, 3.0, 30.0, 300.0])
    assert np.allclose(ladder_response([1e9, 3e9, 2e9], [1e-12, 4e-12, 2e-12], f), Hn(2j * np.pi * f), rtol=1e-10)
