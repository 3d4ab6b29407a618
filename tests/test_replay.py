"""Replaying a run's steps (nonlinear.radau RECORD / REPLAY, nonlinear.model.simulate(grid=...)):
the same steps, the collocation solution on them, differences that are the derivative of one
discrete map, and a clear stop where a grid cannot carry a run."""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest

from linhydro.errors import LabError
from linhydro.lab import load_lab
from nonlinear.radau import RECORD, REPLAY, RadauWork, make_advance


@numba.njit
def _decay(t, y, dy, aux, k):
    # a slow decay at rate k[0], and a stiff state following sin t at rate 1000 /s
    dy[0] = -k[0] * y[0]
    dy[1] = -1000.0 * (y[1] - math.sin(t))


@pytest.fixture(scope="module")
def advance():
    return make_advance(_decay)


def _run(advance, k, t_eval, rtol, mode, grid):
    y0 = np.array([1.0, 0.0])
    aux = np.zeros(1)
    args = (np.array([k]),)
    work = RadauWork.start(_decay, 0.0, y0, 1e-6, aux, args)
    out = np.zeros((t_eval.size, 2))
    typ = np.ones(2)
    while (status := work.advance(advance, float(t_eval[-1]), 50, rtol, rtol * typ, typ, t_eval, out, aux, args,
                                  grid, mode)) == 1:
        if mode == RECORD and grid.size < work.nsteps + 50:
            grid = np.concatenate([grid, np.empty(grid.size + 50)])
    return status, work, out, grid


def test_a_replay_takes_the_recorded_steps_and_reproduces_the_run(advance):
    t_eval = np.linspace(0.0, 4.0, 41)
    status, rec, out, grid = _run(advance, 1.3, t_eval, 1e-5, RECORD, np.empty(100))
    grid = grid[:rec.nsteps]
    assert status == 0 and np.all(np.diff(grid) > 0) and grid[-1] == 4.0
    status, rep, out2, _ = _run(advance, 1.3, t_eval, 1e-5, REPLAY, grid)
    # on a smooth RHS the tight Newton converges on every recorded step: no halving, no fallback
    assert status == 0 and rep.nsteps == rec.nsteps and rep.n_halved == 0 and rep.n_loose == 0
    # the same steps, Newton converged tighter: the two differ by the adaptive run's Newton error,
    # at most its tolerance sqrt(rtol) of the error scale rtol (|y| + 1)
    assert np.abs(out2 - out).max() < 1e-5 * 3.2e-3 * 2


def test_differences_on_one_grid_are_the_sensitivity(advance):
    # y0(t) = exp(-k t): dy0/dk = -t exp(-k t).  On one grid the discrete solution is a smooth
    # function of k, so a difference with a step of 1e-7 of k is its derivative: the sensitivity,
    # off by the derivative in k of the method's global error e(t), about t e / (k^-1) <= 2 t_end
    # max|e| here (e grows with k t).  Between two adaptive runs the steps themselves move with k
    # (each step size is a continuous function of the error estimate), and that adds its own term
    t_eval = np.linspace(0.0, 4.0, 41)
    k, dk = 1.3, 1.3e-7
    _, rec, adaptive, grid = _run(advance, k, t_eval, 1e-5, RECORD, np.empty(100))
    grid = grid[:rec.nsteps]
    _, _, a, _ = _run(advance, k, t_eval, 1e-5, REPLAY, grid)
    _, _, b, _ = _run(advance, k + dk, t_eval, 1e-5, REPLAY, grid)
    _, _, b_adaptive, _ = _run(advance, k + dk, t_eval, 1e-5, RECORD, np.empty(100))
    exact = -t_eval * np.exp(-k * t_eval)
    global_error = np.abs(a[:, 0] - np.exp(-k * t_eval)).max()
    replayed = np.abs((b[:, 0] - a[:, 0]) / dk - exact).max()
    between_adaptive = np.abs((b_adaptive[:, 0] - adaptive[:, 0]) / dk - exact).max()
    assert replayed < 2 * t_eval[-1] * global_error
    assert between_adaptive > 3 * replayed       # (measured: 6.5e-5 against 3.5e-6)


def test_a_grid_that_ends_early_stops_with_a_status(advance):
    t_eval = np.linspace(0.0, 4.0, 41)
    _, rec, _, grid = _run(advance, 1.3, t_eval, 1e-5, RECORD, np.empty(100))
    status, rep, _, _ = _run(advance, 1.3, t_eval, 1e-5, REPLAY, grid[:rec.nsteps // 2])
    assert status == -2 and rep.nsteps == rec.nsteps // 2


def test_simulate_replays_a_lab_run_and_refuses_what_it_cannot():
    from nonlinear.model import ReplayError, simulate

    lab = load_lab("seed_baseline")
    base = simulate(lab, 0.5, rtol=1e-5, atol_scale=1.0, record=True)
    assert base.grid is not None and base.grid.size == base.nsteps and base.grid[-1] == 0.5
    again = simulate(lab, 0.5, rtol=1e-5, atol_scale=1.0, grid=base.grid)
    assert again.nsteps == base.nsteps
    p, q = base.signals["lf2.pressure"], again.signals["lf2.pressure"]
    # the replay's Newton is 10x tighter: the runs agree to the adaptive Newton's error, about
    # sqrt(rtol) of the error scale (rtol times the 20.7 MPa set pressure: 207 Pa), 0.7 Pa
    assert np.abs(p - q).max() < 2.0
    with pytest.raises(ReplayError, match="replayed grid did not carry"):
        simulate(lab, 0.5, rtol=1e-5, atol_scale=1.0, grid=base.grid[: base.grid.size // 2])
    with pytest.raises(LabError, match="compiled Radau"):
        simulate(lab, 0.5, compiled=False, record=True)


def test_a_replay_error_crosses_a_process_pool_intact():
    # a fit's differences are replayed on a process pool: a grid that does not carry a trial raises
    # ReplayError in the worker, which must reach the fit as itself (it falls back to adaptive runs
    # on exactly that), with its field and sentence
    import pickle

    from linhydro.errors import LabError
    from nonlinear.model import ReplayError

    for exc in (ReplayError("simulate.grid", "the grid ends at 1.2 s, before t_end 2 s."),
                LabError("line.main.length", "must be positive; got -3 m.")):
        back = pickle.loads(pickle.dumps(exc))
        assert type(back) is type(exc) and (back.field, back.message, str(back)) == (exc.field, exc.message, str(exc))
