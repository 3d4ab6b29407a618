"""The compiled Radau IIA integrator (nonlinear.radau): closed forms, SciPy's algorithm step for
step, slicing that changes nothing, a clear stop at a singularity, and the lab baseline against
an independent reference."""

from __future__ import annotations

import numba
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from linhydro.lab import load_lab
from nonlinear.check import run_check
from nonlinear.radau import _NLU, _T, RadauWork, make_advance

# a stiff linear system: one slow mode (1 /s) and a fast oscillatory pair (-1000 +- 10i /s)
A = np.array([[-1.0, 0.5, 0.0], [0.0, -1000.0, 10.0], [0.0, -10.0, -1000.0]])
Y0 = np.array([1.0, 1.0, 2.0])


@numba.njit
def _linear(t, y, dy, aux, a):
    for i in range(y.size):
        s = 0.0
        for j in range(y.size):
            s += a[i, j] * y[j]
        dy[i] = s


@numba.njit
def _blow_up(t, y, dy, aux):
    dy[0] = y[0] * y[0]        # y = 1/(1 - t): infinite at t = 1


@pytest.fixture(scope="module")
def linear_advance():
    return make_advance(_linear)


def _run(advance, fun, y0, t_end, rtol, t_eval, args, max_steps=10**6, typ=None):
    typ = np.ones(y0.size) if typ is None else typ
    aux = np.zeros(1)
    work = RadauWork.start(fun, 0.0, y0, 1e-6, aux, args)
    out = np.zeros((t_eval.size, y0.size))
    while (status := work.advance(advance, t_end, max_steps, rtol, rtol * 1e-3 * typ, typ, t_eval, out, aux,
                                  args)) == 1:
        pass
    return status, work, out


@pytest.mark.parametrize("rtol", [1e-3, 1e-5, 1e-7])
def test_stiff_linear_system_against_the_matrix_exponential(linear_advance, rtol):
    t_eval = np.linspace(0.0, 5.0, 51)
    status, work, out = _run(linear_advance, _linear, Y0, 5.0, rtol, t_eval, (A,))
    exact = np.array([expm(A * t) @ Y0 for t in t_eval])
    assert status == 0 and work.n_out == t_eval.size
    # a 5th-order method held to rtol (|y| <= 2 here): the global error stays below rtol
    assert np.abs(out - exact).max() < rtol
    # and it is L-stable: the fast modes (|lambda| = 1000) do not set the step
    assert work.nsteps < 100 * (-np.log10(rtol))


@pytest.mark.parametrize("rtol", [1e-4, 1e-6])
def test_same_steps_as_scipys_radau(linear_advance, rtol):
    # on a linear system any difference Jacobian is exact to rounding, so the port takes SciPy's
    # steps: the same LU and Jacobian counts, the same RHS count less the Jacobian's columns
    # (SciPy does not count those), the same output to rounding
    t_eval = np.linspace(0.0, 5.0, 26)
    _, work, out = _run(linear_advance, _linear, Y0, 5.0, rtol, t_eval, (A,))
    ref = solve_ivp(lambda t, y: A @ y, (0.0, 5.0), Y0, method="Radau", rtol=rtol, atol=rtol * 1e-3,
                    t_eval=t_eval, first_step=1e-6)
    assert int(work.st[_NLU]) == ref.nlu and work.njev == ref.njev
    assert work.nfev - Y0.size * work.njev == ref.nfev
    np.testing.assert_allclose(out, ref.y.T, rtol=0, atol=1e-12)


def test_slicing_changes_no_step(linear_advance):
    t_eval = np.linspace(0.0, 5.0, 101)
    _, whole, out_whole = _run(linear_advance, _linear, Y0, 5.0, 1e-6, t_eval, (A,))
    _, sliced, out_sliced = _run(linear_advance, _linear, Y0, 5.0, 1e-6, t_eval, (A,), max_steps=3)
    assert sliced.nsteps == whole.nsteps
    np.testing.assert_array_equal(out_sliced, out_whole)


def test_a_singularity_stops_with_a_status_not_a_hang():
    advance = make_advance(_blow_up)
    t_eval = np.linspace(0.0, 2.0, 21)
    status, work, out = _run(advance, _blow_up, np.array([1.0]), 2.0, 1e-6, t_eval, ())
    assert status == -1
    assert abs(work.st[_T] - 1.0) < 1e-3         # it got to the singularity, and stopped there
    before = t_eval < 0.95
    assert work.n_out >= before.sum()
    np.testing.assert_allclose(out[before, 0], 1.0 / (1.0 - t_eval[before]), rtol=1e-4)


def test_baseline_measures_against_an_lsoda_reference():
    # issue 3's accuracy target: every measure at the working tolerance within 0.5 % of a
    # reference at rtol 1e-8, here from a different integrator (SciPy's LSODA)
    lab = load_lab("seed_baseline")
    got, sim = run_check(lab, rtol=1e-5)
    ref, _ = run_check(lab, rtol=1e-8, method="LSODA")
    assert sim.method == "numba-Radau" and got["solver"]["method"] == "numba-Radau"
    for k in ("ripple_amplitude", "peak_pressure", "min_pressure", "tracking_error_min_percent",
              "tracking_error_max_percent", "peak_pump_flow", "settling_time"):
        x, y = got["measures"][k], ref["measures"][k]
        assert abs(x - y) <= 5e-3 * abs(y), (k, x, y)


@pytest.mark.parametrize(("name", "max_groups"), [("seed_rc_filter", 12), ("seed_baseline_return_lines", 12),
                                                 ("zema_rig", 7), ("seed_baseline+unsteady", 12)])
def test_the_jacobian_structure_holds_every_dependence(name, max_groups):
    # the grouped differences write only the declared structure: a dependence it missed would
    # leave a zero in J (slower Newton, never a wrong solution, but say so here)
    from nonlinear.model import build_plant, initial_state, jacobian, jacobian_sparsity
    from nonlinear.radau import column_groups

    if name.endswith("+unsteady"):      # every line with frequency-dependent friction: 3 more states a segment
        from dataclasses import replace

        base = load_lab(name.split("+")[0])
        lab = base.replace(lines=tuple(replace(ln, unsteady_friction=1.0) for ln in base.lines))
    else:
        lab = load_lab(name)
    plant = build_plant(lab)
    structure = jacobian_sparsity(plant).toarray()
    y = initial_state(plant)
    rng = np.random.default_rng(1)
    for t in (0.0, 5.2):
        J = jacobian(plant, y * (1 + 0.01 * rng.standard_normal(y.size)) + 1e3 * rng.random(y.size) * (y != 0), t)
        missed = np.argwhere((J != 0) & ~structure)
        assert missed.size == 0, f"(row, column) dependences the structure misses: {missed[:5].tolist()}"
    indptr, indices, groups = column_groups(structure)
    assert groups.max() + 1 <= max_groups        # the lines' tridiagonal pattern: few groups, whatever the length
    for g in range(groups.max() + 1):
        cols = np.flatnonzero(groups == g)
        assert not (structure[:, cols].sum(axis=1) > 1).any()


def _network_structure(n_chain: int = 12, n_branches: int = 3, seed: int = 1) -> np.ndarray:
    """A lab-like Jacobian structure: chains of states (line segments) joined at a few hubs (nodes),
    numbered so that a dense ordering has a wide band."""
    rng = np.random.default_rng(seed)
    n = n_branches * n_chain + 1
    s = np.eye(n, dtype=bool)
    order = rng.permutation(n)                  # scattered numbering, as a plant's states are
    for b in range(n_branches):
        prev = 0
        for k in range(n_chain):
            cur = 1 + b * n_chain + k
            s[order[prev], order[cur]] = s[order[cur], order[prev]] = True
            prev = cur
    return s


@pytest.mark.parametrize("dtype", [float, complex])
def test_band_lu_in_the_narrowing_order_solves_as_a_dense_solve(dtype):
    from nonlinear.radau import _factor, _solve, band_order

    s = _network_structure()
    n = s.shape[0]
    perm, kl, ku = band_order(s)
    assert sorted(perm.tolist()) == list(range(n))
    rows, cols = np.nonzero(s[np.ix_(perm, perm)])
    assert kl == (rows - cols).max() and ku == (cols - rows).max()
    assert kl + ku < n // 3                           # the order narrows the band (chains: about 2 x branches)
    rng = np.random.default_rng(2)
    J = np.where(s, rng.normal(size=(n, n)), 0.0)
    J[np.diag_indices(n)] = 0.0                       # M = mu/h I - J: a diagonal small against the rest,
    h = 100.0                                         # so that partial pivoting interchanges rows
    lur, luc = np.empty((n, n)), np.empty((n, n), dtype=complex)
    pr, pc = np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64)
    _factor(h, J, lur, pr, luc, pc, perm, kl, ku)
    assert (pr != np.arange(n)).any()                 # rows were interchanged
    from nonlinear.radau import MU_COMPLEX, MU_REAL
    mu, lu, piv = (MU_REAL, lur, pr) if dtype is float else (MU_COMPLEX, luc, pc)
    M = mu / h * np.eye(n) - J
    b = rng.normal(size=n) + (1j * rng.normal(size=n) if dtype is complex else 0.0)
    x = b.copy()
    _solve(lu, piv, perm, kl, ku, x, np.empty(n, dtype=x.dtype))
    assert np.linalg.cond(M) < 1e4
    np.testing.assert_allclose(M @ x, b, rtol=0, atol=1e-12 * np.abs(b).max() * np.linalg.cond(M))
