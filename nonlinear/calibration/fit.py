"""Fit a lab's parameters to measured data with the nonlinear checker (issue 5, step 1-2).

Bounded least squares (:func:`nonlinear.calibration.search.hybrid_least_squares`: Gauss-Newton
where the residual falls fast, BFGS where it stays large, as it does where the model lacks
something) over the named parameters, each positive one fitted as log10 of its SI value (scale-free), a signed one (a
ripple's phase: its range reaches below zero) as it is, simulating the lab with
:func:`nonlinear.model.simulate` for every evaluation.  The residual vector stacks every
measured, non-command signal, each scaled by its own spread and by 1/sqrt(its sample count) so
that psi and mm, and a 10 Hz flow beside a 100 Hz pressure, weigh alike.  Each signal is
compared on its own time base (:meth:`Measurements.time_of`); the model runs once, to the latest
measured time, at the highest sample rate of any signal (at most 4 kHz).  The search's Jacobian
is forward differences at its start (:data:`DIFF_STEP`), every run replayed on the steps of the
run at that point (:data:`FIT_RTOL`), and Broyden's update after on Gauss-Newton steps
(:data:`BROYDEN`; exact differences where the search takes a BFGS step); the search
stops once its steps are small against the parameters' standard errors (:data:`STOP_SHARE`);
the outputs at every point it evaluated are kept, so the optimum is never simulated again
(``FitResult.model``).
95 % confidence intervals come from the Jacobian at the optimum and a HAC (Newey-West) sandwich
``(J^T J)^-1 Omega (J^T J)^-1`` whose ``Omega`` is the long-run covariance of the scores
(:mod:`nonlinear.calibration.covariance`): they hold when the residual is coloured, as a model
error the fit does not model always is (the i.i.d. form held the truth in 34-36 % of coloured
records where it claimed 95 %, ``tests/test_coverage.py``); a
parameter whose interval spans more than a factor 10 (a signed one: more than pi), or a
near-singular J^T J (condition > 1e10), is reported as not identifiable from these data.
A local interval can also be false where it is narrow: on a ridge the cost's curvature at the
optimum says nothing of how far it stays low, and a kink (an accumulator's bladder seating just
below the fitted precharge) makes it narrow there.  So the interval of a parameter correlated with
another beyond :data:`PROFILE_CORRELATION`, or of a precharge fitted with its gas volume, is
checked against the cost itself (:func:`profile_interval`: held at its ends, the others refitted):
where the cost does not rise as the interval implies, the profile's interval replaces it, and
where it stays short of that rise to the fit range's end, the parameter is "not determined" by
these data, said in one sentence with the reason (``determined`` False in ``FitResult.params``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from linhydro.errors import LabError
from linhydro.lab import Lab
from linhydro.transducer import QUANTITY_UNITS
from nonlinear.calibration.covariance import mean_test, sandwich_covariance
from nonlinear.calibration.data import Measurements
from nonlinear.calibration.paths import get_param, param_decl, with_params
from nonlinear.calibration.residuals import residual_report
from nonlinear.calibration.search import hybrid_least_squares
from nonlinear.model import ReplayError, simulate

__all__ = ["FitResult", "simulate_like", "simulate_run", "recorded", "driven_by", "fit", "parse_fit_spec", "param_unit",
           "noise_level", "offset_estimate", "offset_signal"]


@dataclass
class FitResult:
    """Fitted values with intervals, the fitted lab, and the residual reports before and after."""

    params: dict[str, dict[str, Any]]
    lab: Lab
    before: dict[str, dict[str, Any]]
    after: dict[str, dict[str, Any]]
    evaluations: int        # every simulation the fit ran (the search's, and the ones around it)
    warnings: list[str] = field(default_factory=list)
    #: the fitted lab's outputs at the measured times (:func:`simulate_like` of ``lab``), so that a
    #: caller needs no simulation of its own to judge the fit
    model: dict[str, np.ndarray] | None = None
    #: evaluations a frozen ``grid`` did not carry (each then ran adaptively: the cost is not smooth there)
    fallbacks: int = 0
    #: the cost's curvature at the optimum, for predictions without a simulation: ``paths`` (the
    #: searched parameters, offsets projected out), ``x`` (their fit coordinates: log10 where
    #: ``logs``), ``jtj`` (the Gauss-Newton matrix J^T J of the stacked residual) and ``rss`` (its
    #: sum of squares), and where the fit took intervals, ``jac`` (J itself, at ``x``: a warm
    #: start's first Jacobian, ``fit(warm=...)``); None where nothing was searched
    curvature: dict[str, Any] | None = None


COMMAND_MATCH = 0.005   # a recorded command within 0.5 % of its range of the lab's keeps the lab's form


def driven_by(lab: Lab, meas: Measurements) -> Lab:
    """The lab with every loadframe command the data recorded replaced by that recording.

    Where the lab file's own command reproduces the recording (within ``COMMAND_MATCH`` of its
    range at every sample), the lab's exact form is kept: interpolating a sampled sine or step
    between its samples would add an error of its own (0.2 % of a 10 Hz sine at 500 Hz).
    Only commands on the main time base ``meas.t`` drive; :func:`fit` warns about any other.
    """
    from dataclasses import replace

    from linhydro.commands import Profile

    lfs = []
    for lf in lab.loadframes:
        rec = _commands(meas).get(f"{lf.name}.command")
        if rec is not None:
            span = float(np.ptp(rec)) or 1e-12
            if float(np.max(np.abs(lf.command.position(meas.t) - rec))) > COMMAND_MATCH * span:
                lf = replace(lf, command=Profile(meas.t, rec, "measured"))
        lfs.append(lf)
    return lab.replace(loadframes=tuple(lfs))


def _commands(meas: Measurements) -> dict[str, np.ndarray]:
    """The recorded loadframe commands on the main time base (the ones that drive and are inputs)."""
    return {n: v for n, v in meas.signals.items() if n.endswith(".command") and n not in meas.times}


def _sim_span(meas: Measurements) -> tuple[float, float]:
    """(end time, sample rate) a simulation needs to cover every signal on its own time base."""
    bases = [meas.t] + [meas.time_of(n) for n in meas.times if n in meas.signals]
    for name in meas.signals:
        t0 = float(meas.time_of(name)[0])
        if t0 < 0:
            raise LabError("--data", f"the signal {name!r} starts at t = {t0:g} s; the simulation starts from rest "
                           f"at 0 s, so measured times must be >= 0.")
    t_end = max(float(b[-1]) for b in bases)
    rate = max(1.0 / float(np.median(np.diff(b))) for b in bases)
    return t_end, min(rate, 4000.0)


#: The integrator's relative tolerance in a fit.  The fit's Jacobian is differences between runs
#: replayed on one run's steps (:func:`fit`'s ``differences``; :data:`nonlinear.radau.REPLAY`), so
#: it is the derivative of one discrete map whatever the tolerance, and the tolerance need only
#: keep the outputs' integration error far below what the data resolve.  Measured on
#: benchmarks/labs/outside_two_frames.toml (2.5 s against rtol 1e-10, ``python
#: benchmarks/bench_replay.py``): at rtol 1e-5, atol_scale 1 the pressures' error is about 1 Pa rms
#: (5 Pa at most at the frames, 81 Pa at the pump; the signals' spreads are 1-2 bar) in 6.7 times
#: fewer steps than at rtol 1e-6, atol_scale 1e-3; a precharge's difference is off by 2e-5 of
#: itself replayed, 2e-3 between adaptive runs.  Before the replay, differences between adaptive
#: runs needed rtol 1e-6: on the weak viscous-friction fit of tests/test_calibrate.py (truth 6000
#: N s/m) rtol 1e-5 gave 2980 (95 % 2170-4100, the truth outside), 1e-6 8205 (3120-21580).
FIT_RTOL = 1e-5

#: The integrator's absolute tolerance in a fit, as a fraction of rtol times each state's size
#: (:data:`nonlinear.model.ATOL_SCALE`): pressures to rtol times the set pressure (207 Pa for a
#: 3000 psi pump), flows to rtol times the pump's flow.  At 1e-3 the near-zero states -- a return
#: line's pressures, a hardline's segment flows -- were resolved to 0.02 Pa and 1e-12 m^3/s, and set
#: the step: 3.5 times the steps on the two-frame lab above.
FIT_ATOL_SCALE = 1.0

#: The integrator's tolerances for the fits over several records (:mod:`nonlinear.calibration.records`,
#: whose differences are SciPy's between adaptive runs, not replayed): the tight ones the fits were
#: first measured with.  Synthetic data take the atol_scale and a tighter rtol
#: (:data:`nonlinear.calibration.synth.TRUTH_RTOL`).
TIGHT_RTOL = 1e-6
TIGHT_ATOL_SCALE = 1e-3


def simulate_like(lab: Lab, meas: Measurements, rtol: float = FIT_RTOL,
                  atol_scale: float = FIT_ATOL_SCALE) -> dict[str, np.ndarray]:
    """The lab's model outputs at the measurement times, for the measured signals.

    Each signal is interpolated at its own times (``meas.time_of(name)``); the simulation runs to
    the latest of them.  Commands recorded in the data drive the simulation; anything not recorded
    comes from the lab.  ``rtol``, ``atol_scale``: the integrator's (default the fit's; the loop's
    signatures take a looser rtol, :data:`nonlinear.calibration.effects.SCREEN_RTOL`).
    """
    return simulate_run(lab, meas, rtol, atol_scale)[0]


def simulate_run(lab: Lab, meas: Measurements, rtol: float = FIT_RTOL, atol_scale: float = FIT_ATOL_SCALE,
                 record: bool = False, grid: np.ndarray | None = None
                 ) -> tuple[dict[str, np.ndarray], np.ndarray | None]:
    """:func:`simulate_like`, and the run's steps.

    ``record`` keeps each step's end (returned second); ``grid`` takes those steps instead of
    choosing them (:func:`nonlinear.model.simulate`'s replay, raising
    :class:`nonlinear.model.ReplayError` where the grid does not carry the run).
    """
    t_end, rate = _sim_span(meas)
    sim = simulate(driven_by(lab, meas), t_end, rtol=rtol, atol_scale=atol_scale, sample_rate=rate, record=record,
                   grid=grid)
    out = {name: np.interp(meas.time_of(name), sim.t, y) for name, y in recorded(lab, sim, meas.signals).items()}
    return out, sim.grid


def _replay_job(args: tuple) -> dict[str, np.ndarray]:
    """:func:`simulate_run` of ``(lab, meas, rtol, atol_scale, grid)`` on ``grid`` (a process pool's job)."""
    lab, meas, rtol, atol_scale, grid = args
    return simulate_run(lab, meas, rtol, atol_scale, grid=grid)[0]


def recorded(lab: Lab, sim: Any, names: Any) -> dict[str, np.ndarray]:
    """The signals ``names`` of a simulation as the lab's transducers record them (on ``sim.t``).

    A signal without a ``[[transducer]]`` is recorded as it is (:mod:`linhydro.transducer`).
    """
    from linhydro.transducer import apply_transducer

    trs = {tr.signal: tr for tr in lab.transducers}
    out = {}
    for name in names:
        if name not in sim.signals:
            raise LabError("--data", f"the model has no output {name!r} to compare with the data.")
        y = sim.signals[name]
        out[name] = apply_transducer(trs[name], sim.t, y) if name in trs else y
    return out


def parse_fit_spec(spec: str, lab: Lab) -> tuple[str, float, float]:
    """``path`` or ``path=lo..hi`` (SI numbers or quantities) -> (path, lower, upper) in SI.

    A sensor offset (``transducer.<signal>.offset``) takes no range: it is signed and fitted in
    closed form (:func:`fit`).
    """
    from linhydro.units import to_si

    path, _, rng = spec.partition("=")
    path = path.strip()
    decl = param_decl(path)
    if offset_signal(path) is not None:      # signed and linear: projected out, no range needed
        if rng:
            raise LabError("--fit", f"{spec!r}: a sensor offset is fitted in closed form; give no range.")
        return path, -math.inf, math.inf
    x0 = get_param(lab, path)
    if rng:
        lo_s, _, hi_s = rng.partition("..")
        def conv(text: str) -> float:
            text = text.strip()
            try:
                return float(text)          # a bare number is taken in the declared SI unit
            except ValueError:
                return to_si(text, decl.unit, f"--fit {path}")

        try:
            lo, hi = conv(lo_s), conv(hi_s)
        except ValueError:
            raise LabError("--fit", f"{spec!r}: write the range as lo..hi, e.g. {path}=1e-13..1e-10") from None
    else:
        if x0 <= 0:
            raise LabError("--fit", f"{path} is {x0:g} in the lab file; give a range, e.g. {path}=lo..hi.")
        lo, hi = x0 / 30.0, x0 * 30.0
    if not (0 < lo < hi):
        raise LabError("--fit", f"{spec!r}: the range must be 0 < lo < hi (the fit works in log space).")
    return path, lo, hi


def param_unit(path: str) -> str:
    """The SI unit of a parameter path; a sensor offset's is its signal's quantity's."""
    sig = offset_signal(path)
    return QUANTITY_UNITS[sig.rpartition(".")[2]] if sig else param_decl(path).unit


def noise_level(y: np.ndarray) -> float:
    """A robust estimate of a signal's white measurement noise: median |dy| / 0.954.

    For white noise of standard deviation s, successive differences have deviation s sqrt(2) and
    a median absolute value 0.6745 s sqrt(2) = 0.954 s; the median ignores the signal's own
    steps and transients.  At least one quantisation step of the recording, so a flat record
    does not get an infinite weight.
    """
    d = np.abs(np.diff(y))
    step = float(np.min(d[d > 0])) if np.any(d > 0) else 1.0
    return max(float(np.median(d)) / 0.954, step)


def _scales(meas: Measurements, weighting: str = "spread") -> dict[str, float]:
    if weighting == "noise":
        return {n: noise_level(v) for n, v in meas.signals.items()}
    if weighting != "spread":
        raise LabError("--weighting", f"got {weighting!r}; expected \"spread\" (each signal scaled by its "
                       "standard deviation) or \"noise\" (by its measurement noise: weighted least squares).")
    return {n: float(np.std(v)) or 1.0 for n, v in meas.signals.items()}


def residual_weights(meas: Measurements, names: list[str], weighting: str = "spread") -> dict[str, float]:
    """Each signal's weight in a fit's stacked residual [1/SI]: "spread", one over the signal's
    standard deviation and the root of its sample count (every signal weighs alike whatever its
    length); "noise", one over its measurement noise (maximum likelihood)."""
    scale = _scales(meas, weighting)
    return {n: 1.0 / (scale[n] * (1.0 if weighting == "noise" else math.sqrt(meas.signals[n].size)))
            for n in names}


def offset_estimate(measured: np.ndarray, modelled: np.ndarray) -> tuple[float, float]:
    """A sensor offset's least-squares value, the mean misfit, and its standard error [SI].

    The standard error is the HAC one of the mean (:func:`nonlinear.calibration.covariance.mean_test`):
    std / sqrt(N) holds for a white residual only, and a misfit the model leaves is not white.
    """
    test = mean_test(measured - modelled)
    return float(test["mean"]), float(test["se"])


def offset_signal(path: str) -> str | None:
    """The signal a ``transducer.<signal>.offset`` path shifts (``None`` for any other path)."""
    parts = path.split(".")
    if len(parts) == 3 and parts[0] == "transducer" and parts[2] == "offset":
        return parts[1].replace(":", ".")
    return None


def _fitted_signals(meas: Measurements) -> list[str]:
    return [n for n in meas.signals if not n.endswith(".command")]


#: The finite-difference step of a fit's Jacobian in the fit's coordinate: ``DIFF_STEP`` in log10
#: of a positive parameter (a 0.23 % change of the value), ``DIFF_STEP * max(1, |x|)`` for a signed
#: one (a phase), large against the integration error (:data:`FIT_RTOL`) and small against an
#: interval.  (It was ``DIFF_STEP * max(1, |x|)`` in log10 too, so a precharge, log10 7.1 in Pa,
#: took a 1.7 % step, 0.8 of its standard error on the outside two-frame recording: the forward
#: difference's bias, half a step's curvature, put its optimum 0.35 of a standard error off, where
#: every trial the search then made was rejected.)  SciPy's relative step
#: (``diff_step * |x|``) shrank with |x| to 1e-7 of a decade where the value is near 1 (a line's
#: unsteady-friction weight starts at exactly 1, log10 = 0: scipy then takes 1.5e-8), where the
#: differences are integration noise and the search crept up in steps doubling from 4e-4 (38
#: simulations on the seed's precharge case where 12 do).
DIFF_STEP = 1e-3
#: ... and at most this share of the parameter's standard error once the search knows it (a
#: precharge known to +-0.6 % took a 0.23 % step, 0.74 of its standard error: two searches ended
#: 0.35 of it apart, the difference's bias)
DIFF_SE_SHARE = 0.05

#: The search's Jacobian after its first: Broyden's rank-one update along each accepted step (the
#: secant condition J dx = df; Broyden 1965, Dennis & Schnabel 1983 s. 8.1) instead of new
#: differences, k simulations saved at every step; the intervals still come from differences at
#: the optimum.  Measured on tests/test_effects.py's Coulomb-friction case (one process): 222 -> 165
#: simulations, the friction 2577.798 -> 2577.791 N (its 95 % interval 2379-2793 N either way), the
#: same effects accepted; on its precharge case 193 -> 150, the precharge moving by 4e-6 of itself.
BROYDEN = True

#: The search stops where its Newton step (the model Hessian's, :mod:`nonlinear.calibration.search`)
#: moves every parameter by less than this share of its standard error (the HAC one its interval
#: takes, from the search's Jacobian), or by less than the difference step (:data:`DIFF_STEP`,
#: what forward differences resolve): the optimum is then known far better than the data know the
#: parameter.  (A rule on the step just taken stopped
#: searches short: far from the optimum the residual, and so the HAC error, is large.)  SciPy's xtol is relative
#: to |x|, which for a log10 coordinate near 0 (a weight near 1) is an absolute 1e-8 of a decade:
#: on benchmarks/labs/outside_two_frames.toml a line's unsteady-friction weight took 20
#: simulations, the last 9 of them moving it by less than 2e-6 of itself, its interval +-18 %.
STOP_SHARE = 0.01
#: near its optimum (the Gauss-Newton step within this many times :data:`STOP_SHARE` of a standard
#: error) a search also stops at a trial within :data:`STOP_SHARE` of one of its accepted point: its
#: trust region shrinking onto the optimum, the trials rejected by the cost's integration noise
SETTLED_PROBE = 10.0
#: a screening fit (``bic_tol``) gives up where even this many times the RSS fall its quadratic model
#: promises leaves it above the lab's own.  On the outside two-frame recording each of three gas
#: heat-transfer time constants (their rest state isothermal, the lab's gas polytropic) started 5-52 %
#: above the lab's RSS, its model promised a few per cent, and after 4-14 simulations it ended
#: 4-52 % above: never a candidate.  Of the 20 screening fits of that run, none that beat the lab
#: would have been stopped by this rule; the largest ratio of a fit's eventual fall to the one its
#: model promised at its start was 9.7 (a fit that started below the lab's RSS)
GIVE_UP = 10.0

#: a fit "ends at" an end of its range within this fraction of the range (in the fit's own coordinate:
#: log10 for a range spanning a decade or more): the solver stops short of a bound by its xtol, which
#: is relative to the value, so an absolute tolerance missed an exponent at 1.69998 of 1.0-1.7
AT_BOUND = 1e-3


class _Settled(Exception):
    """A fit's search has settled (:data:`STOP_SHARE`): raised from its residual to end it."""


def bound_reached(x: float, lo: float, hi: float) -> str:
    """Which end of ``[lo, hi]`` the fitted coordinate ``x`` ended at: ``"lower"``, ``"upper"`` or ``""``.

    Within :data:`AT_BOUND` of the range's width of an end counts as at it.
    """
    tol = AT_BOUND * (hi - lo)
    if x - lo <= tol:
        return "lower"
    if hi - x <= tol:
        return "upper"
    return ""


def time_groups(meas: Measurements, names: list[str]) -> list[list[tuple[int, int]]]:
    """The stacked residual's blocks (start, size), one per signal of ``names``, grouped by time base.

    Signals on one time base are simultaneous: :func:`nonlinear.calibration.covariance.sandwich_covariance`
    adds their scores sample by sample, so one model error seen in two signals counts once.
    """
    groups: list[tuple[np.ndarray, list[tuple[int, int]]]] = []
    i0 = 0
    for n in names:
        t, size = meas.time_of(n), meas.signals[n].size
        for base, blocks in groups:
            if base.size == t.size and np.array_equal(base, t):
                blocks.append((i0, size))
                break
        else:
            groups.append((t, [(i0, size)]))
        i0 += size
    return [blocks for _, blocks in groups]


def _gas_ridge_warnings(lab: Lab, meas: Measurements, params: Mapping[str, Any]) -> list[str]:
    """A warning for each accumulator whose gas volume and precharge were fitted together.

    Above its precharge the gas law depends on them only through ``V_T P_0^(1/n)`` (``V_T P_0`` with
    gas heat transfer; :mod:`linhydro.components.accumulator`), the oil it holds the one small
    difference, so the data tell them apart only where the pressure at its node falls below the
    precharge (the bladder seated).  The ZeMA rig's 130 bar cycle is the case: PS1 stays above
    146 bar, and the freed precharge runs to where the model's bladder seats (tests/test_zema.py).
    """
    from linhydro.components.registry import components_of, kind_named

    out = []
    for acc in components_of(lab, kind_named("accumulator")):
        vol, pre = f"accumulator.{acc.name}.volume", f"accumulator.{acc.name}.precharge"
        if vol not in params or pre not in params:
            continue
        sig = f"{acc.ports[0]}.pressure"
        seen = (f"the measured {sig} is below it in {np.mean(meas.signals[sig] < acc.precharge):.0%} of its samples"
                if sig in meas.signals else f"{sig} is not measured")
        out.append(f"{vol} and {pre} were fitted together: above the precharge the gas fixes only V_T P_0^(1/n), "
                   f"so the data tell them apart only where the pressure falls below the precharge "
                   f"(fitted {acc.precharge / 1e5:.1f} bar; {seen}).")
    return out


#: |correlation| of two fitted parameters (the sandwich covariance, in the fit's coordinates) above
#: which their local intervals are checked against the cost itself (:func:`profile_interval`): along
#: such a ridge the cost's curvature at the optimum says little about how far it stays low
PROFILE_CORRELATION = 0.95
#: a local interval's end holds where the cost, the parameter held there and the others refitted, has
#: risen by at least this share of what the interval implies (1 for a quadratic cost); below it the
#: profile is followed outwards
PROFILE_FLAT = 0.5
#: each further profile point lies at most this many times as far from the optimum as the one
#: before (:func:`profile_interval` aims it past where a quadratic through the last one ends)
PROFILE_GROWTH = 4.0
#: profile points on each side at most (the last at the fit range's end), and bisections of the
#: last step where the cost jumped past the needed rise (a kink)
PROFILE_STEPS = 4
PROFILE_BISECTIONS = 2
#: simulations of one search of a held refit: it starts on the ridge's linear prediction with the
#: optimum's Jacobian, so a cost near quadratic needs one Gauss-Newton step; a search cut short
#: that is still falling towards the cost a decision hinges on is continued (:func:`held_fit`)
PROFILE_EVALUATIONS = 2
#: chi-square(1) 95 % quantile, 1.96^2
CHI2_95 = 3.841458820694124


def profile_threshold(cov: np.ndarray, bread: np.ndarray, i: int) -> float:
    """The rise of the cost ``||r||^2`` at which parameter ``i``'s profile leaves its 95 % interval.

    Near the optimum the cost is ``S_min + dx^T (J^T J) dx`` (Gauss-Newton).  Held at ``x_i + d``
    with the others refitted, it rises by ``d^2 / B_ii``, ``B = (J^T J)^-1`` the sandwich's bread;
    the local 95 % interval ends at ``d = 1.96 sqrt(Sigma_ii)``, ``Sigma`` the HAC sandwich
    (:func:`nonlinear.calibration.covariance.sandwich_covariance`).  So the profile agrees with the
    local interval where its cost has risen by ``3.84 c_i``, with the scale ``c_i = Sigma_ii / B_ii``:
    for a white residual ``Sigma = s^2 B`` and ``c_i = s^2``, the classic profile-likelihood
    threshold (Venzon & Moolgavkar 1988); for a coloured one the HAC inflation of that parameter's
    variance.  A linear model's profile meets it exactly at the local interval's ends.
    """
    return float(CHI2_95 * float(cov[i, i]) / float(bread[i, i]))


def held_fit(resid: Any, x: np.ndarray, i: int, xi: float, y0: np.ndarray, J0: np.ndarray, lo: np.ndarray,
             hi: np.ndarray, max_evaluations: int = PROFILE_EVALUATIONS, target: float | None = None,
             rounds: int = 3) -> tuple[float, np.ndarray, np.ndarray]:
    """The cost ``||r||^2`` with coordinate ``i`` held at ``xi`` and the others refitted from ``y0``.

    Parameters
    ----------
    resid : callable
        The fit's residual of the full coordinate vector.
    x : ndarray
        The full optimum (its other coordinates are replaced by the refit's).
    i, xi : int, float
        The held coordinate and its value.
    y0 : ndarray
        Where the others start (warm: the ridge's linear prediction, :func:`profile_interval`).
    J0 : ndarray, shape (m, k - 1)
        Their Jacobian to start from (the optimum's, or the previous profile point's); the search
        updates it by Broyden's rank-one rule along its steps (:data:`BROYDEN`), no new differences.
    lo, hi : ndarray
        The full coordinate vector's bounds.
    max_evaluations : int
        Residual evaluations of one search.
    target : float, optional
        A cost the caller compares with: a search that stopped at ``max_evaluations`` above it is
        continued, up to ``rounds`` searches in all, while its last search lowered the cost by more
        than it still lies above the target -- a refit cut short would make the cost rise more than
        it does, and the parameter look determined where it is not.
    rounds : int
        Searches at most (see ``target``).

    Returns
    -------
    (float, ndarray, ndarray)
        The cost, the others' refitted values, their last Jacobian.
    """
    idx = np.array([j for j in range(x.size) if j != i], dtype=int)

    def full(y: np.ndarray) -> np.ndarray:
        z = np.array(x, dtype=float)
        z[idx] = y
        z[i] = xi
        return z

    if idx.size == 0:
        r = resid(full(np.zeros(0)))
        return float(r @ r), np.zeros(0), J0
    seen: dict[bytes, np.ndarray] = {}
    state: list[Any] = []

    def f(y: np.ndarray) -> np.ndarray:
        r = resid(full(y))
        seen[np.asarray(y, dtype=float).tobytes()] = r
        return r

    def jac(y: np.ndarray) -> np.ndarray:
        y = np.asarray(y, dtype=float)
        fy = seen[y.tobytes()] if y.tobytes() in seen else f(y)
        J = J0
        if state:
            y1, f1, J1 = state
            dy = y - y1
            J = J1 + np.outer(fy - f1 - J1 @ dy, dy) / float(dy @ dy) if float(dy @ dy) > 0 else J1
        state[:] = [y.copy(), fy, J]
        return J

    eps = 1e-9 * np.maximum(1.0, np.abs(hi[idx] - lo[idx]))
    y0 = np.clip(np.asarray(y0, dtype=float), lo[idx] + eps, hi[idx] - eps)
    y = y0
    for _ in range(max(rounds, 1)):
        sol = least_squares(f, y, jac=jac, bounds=(lo[idx], hi[idx]), max_nfev=max_evaluations, method="trf",
                            xtol=1e-6, ftol=1e-6)
        r0 = seen.get(np.asarray(y, dtype=float).tobytes())       # where this search started
        before = float(r0 @ r0) if r0 is not None else math.inf
        cost, y = float(sol.fun @ sol.fun), np.asarray(sol.x, dtype=float)
        # converged, already below the target, or falling too slowly to reach it in another search
        if sol.status != 0 or target is None or cost < target or before - cost < cost - target:
            break
        J0 = state[2] if state else J0
        state.clear()
    return cost, y, (state[2] if state else J0)


def profile_interval(resid: Any, x: np.ndarray, r: np.ndarray, J: np.ndarray, cov: np.ndarray, i: int,
                     lo: np.ndarray, hi: np.ndarray) -> dict[str, Any]:
    """Check coordinate ``i``'s local 95 % interval against the cost itself: its profile.

    The coordinate is held at each end of its local interval ``x_i +- 1.96 sqrt(cov_ii)`` and the
    others refitted (:func:`held_fit`, warm-started on the ridge's linear prediction
    ``x_-i + B_-i,i / B_ii d``, ``B = (J^T J)^-1``).  Where the cost has risen there by at least
    :data:`PROFILE_FLAT` of what the interval implies (:func:`profile_threshold`), that end holds.
    Where it has not, the profile is followed outwards, each point a fifth past where a quadratic
    through the optimum and the last point reaches the needed rise (at least 1.5 and at most
    :data:`PROFILE_GROWTH` times as far), the last of :data:`PROFILE_STEPS` at the fit range's end,
    until the rise reaches what a 95 % interval needs: the profile's end is then the outer end of
    that step after at most :data:`PROFILE_BISECTIONS` halvings (a little wide, never narrow);
    where only the range's end itself reaches it, or not even that, that side is not determined
    by the data.  Another parameter held at its own range's end can end the ridge: the interval is
    then the one the fit's ranges allow.  A held refit is carried only as far as the decision
    needs (:func:`held_fit`), so a flat point's rise is an upper bound.

    Parameters
    ----------
    resid : callable
        The fit's residual of the full coordinate vector (each call one simulation).
    x, r, J : ndarray
        The optimum, its residual and its Jacobian (the fit's coordinates).
    cov : ndarray
        The sandwich covariance at the optimum.
    i : int
        The coordinate to check.
    lo, hi : ndarray
        The fit's bounds.

    Returns
    -------
    dict
        ``ci`` (the interval in the fit's coordinates: the local ends that hold, the profile's
        elsewhere), ``determined`` (per side, lower and upper: the needed rise reached inside the
        range), ``widened`` (per side), ``points`` (held value, rise as a share of the needed one),
        ``needed`` (the needed rise of ``||r||^2``), ``flat`` (the largest share of it among the
        points short of it), ``drop`` (the largest fall of the cost below the optimum's at a held
        point, as a share of the needed rise: above 1, the fit had stopped short of its optimum) and
        ``simulations`` (the residuals it evaluated).
    """
    bread = np.linalg.inv(J.T @ J)
    need = profile_threshold(cov, bread, i)
    runs = [0]

    def counted(z: np.ndarray) -> np.ndarray:
        runs[0] += 1
        return resid(z)

    s_min = float(r @ r)
    idx = np.array([j for j in range(x.size) if j != i], dtype=int)
    slope = bread[idx, i] / bread[i, i]
    d0 = 1.96 * math.sqrt(float(cov[i, i]))
    xi = float(x[i])
    out: dict[str, Any] = {"ci": [xi - d0, xi + d0], "determined": [True, True], "widened": [False, False],
                           "points": [], "needed": need, "flat": 0.0, "drop": 0.0}

    def held(d: float, side: int, y: np.ndarray, Jy: np.ndarray, d_from: float,
             share: float = 1.0) -> tuple[float, np.ndarray, np.ndarray]:
        cost, y2, J2 = held_fit(counted, x, i, xi + side * d, y + slope * side * (d - d_from), Jy, lo, hi,
                                target=s_min + share * need)
        q = max(cost - s_min, 0.0) / need
        out["drop"] = max(out["drop"], (s_min - cost) / need)
        out["points"].append([float(xi + side * d), float(q)])
        return q, y2, J2

    for s, side in enumerate((-1, 1)):
        room = (xi - lo[i]) if side < 0 else (hi[i] - xi)
        if room <= 0:
            continue
        y, Jy, d_prev, d = x[idx].astype(float), J[:, idx], 0.0, min(d0, room)
        settled = False
        for step in range(PROFILE_STEPS):
            q, y2, J2 = held(d, side, y, Jy, d_prev, PROFILE_FLAT if step == 0 and d == d0 else 1.0)
            if step == 0 and d == d0 and q >= PROFILE_FLAT:
                settled = True                      # the local end holds
                break
            if q >= 1.0:
                # the needed rise lies between the last two points: the bracket is halved while the
                # rise at its outer end is more than twice the needed one, and that end taken -- a
                # profile flat and then kinked is convex there, so an interpolation would put the end
                # too near
                y_lo, d_hi, q_hi = y, d, q
                for _ in range(PROFILE_BISECTIONS):
                    if q_hi <= 2.0:
                        break
                    mid = 0.5 * (d_prev + d_hi)
                    qm, ym, _ = held(mid, side, y_lo, Jy, d_prev)
                    if qm >= 1.0:
                        d_hi, q_hi = mid, qm
                    else:
                        d_prev, y_lo = mid, ym
                        out["flat"] = max(out["flat"], qm)
                out["ci"][s] = float(xi + side * d_hi)
                out["widened"][s] = bool(d_hi > d0)
                # reached only at the range's end itself: the range bounds it, not the data
                out["determined"][s] = bool(d_hi < room)
                settled = True
                break
            out["flat"] = max(out["flat"], q)
            if d >= room:
                break
            # the next point: a fifth past where a quadratic through the optimum and this point
            # reaches the needed rise, at most PROFILE_GROWTH times as far; the last at the range's end
            grow = PROFILE_GROWTH if q <= 0 else min(PROFILE_GROWTH, max(1.5, 1.2 / math.sqrt(q)))
            d_prev, y, Jy = d, y2, J2
            d = room if step >= PROFILE_STEPS - 2 else min(d * grow, room)
        if not settled:
            out["ci"][s] = float(xi + side * room)  # the range's end, and still short of the rise
            out["widened"][s] = bool(room > d0)
            out["determined"][s] = False
    out["simulations"] = runs[0]
    return out


def profile_flags(paths: list[str], cov: np.ndarray, ridge: Mapping[str, str]) -> dict[int, str]:
    """Which fitted coordinates get their interval checked by :func:`profile_interval`, and why.

    Those correlated with another beyond :data:`PROFILE_CORRELATION` in ``cov``, and those named in
    ``ridge`` (path -> reason: an accumulator precharge fitted with its gas volume).
    """
    out: dict[int, str] = {}
    sd = np.sqrt(np.where(np.isfinite(np.diag(cov)) & (np.diag(cov) > 0), np.diag(cov), np.nan))
    for i, p in enumerate(paths):
        if p in ridge:
            out[i] = ridge[p]
            continue
        if not np.isfinite(sd[i]):
            continue
        corr = [(abs(float(cov[i, j]) / (sd[i] * sd[j])), j) for j in range(len(paths))
                if j != i and np.isfinite(sd[j])]
        if corr:
            c, j = max(corr)
            if c > PROFILE_CORRELATION:
                out[i] = f"it trades against {paths[j]}: correlation {float(cov[i, j]) / (sd[i] * sd[j]):.3f}"
    return out


def _ridge_pairs(lab: Lab, paths: list[str]) -> dict[str, str]:
    """Each fitted accumulator precharge whose gas volume is fitted too -> why it is checked."""
    from linhydro.components.registry import components_of, kind_named

    return {f"accumulator.{a.name}.precharge": "fitted with its accumulator's gas volume"
            for a in components_of(lab, kind_named("accumulator"))
            if f"accumulator.{a.name}.precharge" in paths and f"accumulator.{a.name}.volume" in paths}


def _ridge_reason(lab: Lab, meas: Measurements, path: str) -> str:
    """Why the data cannot size an accumulator's precharge fitted with its volume ("" for another path)."""
    from linhydro.components.registry import components_of, kind_named

    for acc in components_of(lab, kind_named("accumulator")):
        if path != f"accumulator.{acc.name}.precharge":
            continue
        sig = f"{acc.ports[0]}.pressure"
        from nonlinear.calibration.findings import display_unit, fmt

        unit, scale = display_unit(path, meas)
        head = "above the precharge the gas fixes only V_T P_0^(1/n) (V_T P_0 with gas heat transfer)"
        if sig not in meas.signals:
            return f"{head}, and {sig} is not measured"
        y = meas.signals[sig]
        return (f"{head}, and the measured {sig} is below the fitted {fmt(acc.precharge / scale)} {unit} in "
                f"{np.mean(y < acc.precharge):.0%} of its samples (its lowest reading {fmt(float(y.min()) / scale)} "
                f"{unit})")
    return ""


def _profile_warning(path: str, lab: Lab, meas: Measurements, pr: Mapping[str, Any], local: tuple[float, float],
                     profiled: tuple[float, float]) -> str:
    """The sentence a user reads where :func:`profile_interval` replaced a local interval (in the data's unit)."""
    from nonlinear.calibration.findings import display_unit, fmt

    unit, scale = display_unit(path, meas)
    u = f" {unit}" if unit else ""
    a, b = (fmt(v / scale) for v in profiled)
    la, lb = (fmt(v / scale) for v in local)
    flat = f"at most {pr['flat']:.0%}" if pr["flat"] >= 0.005 else "less than 1 %"
    if not all(pr["determined"]):
        reason = _ridge_reason(lab, meas, path)
        return (f"{path} is not determined by these data: held anywhere between {a} and {b}{u} with the other "
                f"parameters refitted, the fit's cost rises by {flat} of what a 95 % interval needs "
                f"({pr['why']}{'; ' + reason if reason else ''}); its local interval, {la}-{lb}{u}, does not hold.")
    return (f"{path}: its local 95 % interval, {la}-{lb}{u}, is too narrow ({pr['why']}): held at its end with the "
            f"other parameters refitted, the fit's cost rises by {flat} of what that interval implies; "
            f"its profile's interval, {a}-{b}{u}, replaces it.")


def fit(lab: Lab, meas: Measurements, specs: list[tuple[str, float, float]], max_evaluations: int = 40,
        weighting: str = "spread", start: Mapping[str, float] | None = None,
        lab_model: Mapping[str, np.ndarray] | None = None, profile: bool = True, *,
        grid: np.ndarray | None = None, rtol: float = FIT_RTOL, atol_scale: float = FIT_ATOL_SCALE,
        intervals: bool = True, executor: Any = None, bic_tol: float | None = None,
        warm: Mapping[str, Any] | None = None) -> FitResult:
    """Fit the parameters ``specs`` (path, lower, upper) of ``lab`` to ``meas``.

    The search starts from ``start[path]`` where given, else from the lab's value (clipped into the
    bounds: a parameter the lab has at zero -- an absent effect -- would otherwise start at its
    lower bound, where its signature is too small for the search to move it).

    A sensor offset (``transducer.<signal>.offset``, bounds ignored) is signed and enters the
    residual linearly: for any value of the other parameters its best value is its signal's mean
    misfit, so it is projected out (variable projection) and the log-space search runs over the
    rest; its interval is +-1.96 times the HAC standard error of that signal's mean misfit.

    ``weighting`` "spread" scales each signal's residual by the signal's standard deviation (psi
    and mm weigh alike); "noise" by its measurement noise (:func:`noise_level`), the maximum-
    likelihood weighting when the model is right -- a small signal the model gets structurally
    wrong then cannot outweigh a large one it gets right.

    ``lab_model`` is :func:`simulate_like` of ``lab`` where the caller has it already (the loop
    fits every candidate from the same lab): the residual before the fit is taken from it.  The
    simulations the fit runs are the search's and one at the start without ``lab_model`` (the
    outputs at the search's optimum are kept, not simulated again; a sensor offset shifts its
    signal only, :func:`linhydro.transducer.apply_transducer`), and one more where nothing is
    searched, and the profiles' (``profile``).

    ``grid`` (a run's steps, :func:`simulate_run` with ``record``) freezes the steps: every
    evaluation is replayed on it (adaptive where the replay fails), so the cost is a smooth function
    of the parameters even at a loose ``rtol`` -- a *screening* fit (:mod:`nonlinear.calibration.effects`).
    ``rtol``, ``atol_scale``: the integrator's for every simulation of the fit.  ``intervals`` False
    takes the intervals from the search's own last Jacobian (Broyden-updated, so approximate) and
    runs no profile: no simulation after the search.  ``executor`` (a ``concurrent.futures``
    executor) runs the replays of each Jacobian's differences in parallel.  ``bic_tol`` also stops
    the search where its Newton step would lower ``N ln RSS`` (the BIC's fit term, N the residual's
    length) by less than that: a screening fit's BIC need only rank the candidates
    (:data:`nonlinear.calibration.effects.SCREEN_BIC_TOL`); and, with it, where even
    :data:`GIVE_UP` times the fall its model promises would leave the RSS above the lab's own
    (``lab_model``'s): a candidate that cannot beat the lab as it stands.

    ``warm`` is another fit's ``FitResult.curvature`` at this fit's start (the same searched
    parameters, at the same point): its Jacobian is this search's first, instead of differences
    there.  The loop's final fit at the fit's own tolerance starts where the last joint fit on
    frozen steps ended, whose replayed differences at SCREEN_RTOL are within 2e-4 of the ones at
    this tolerance (``benchmarks/bench_replay.py``): where the Newton step from there is already
    within the stop rule, the answer's intervals come from that Jacobian, and the fit runs one
    simulation instead of one and its differences.

    ``profile`` checks the local interval of each parameter that may be false by its profile
    (module docstring; :func:`profile_flags`, :func:`profile_interval`): each such parameter's row
    gets a ``profile`` (the local interval, the profile's, the held points and their cost rises as
    shares of the needed one), its ``ci95`` the profile's where that differs, and ``determined``
    False, with the sentence as ``not_determined`` and among the warnings, where the data cannot
    size it within its fit range.
    """
    names = _fitted_signals(meas)
    if not names:
        raise LabError("--data", "the data hold only commands; nothing to fit to.")
    _scales(meas, weighting)        # refuses an unknown weighting before any simulation
    if not specs:       # nothing to fit: the lab file's model as it stands, and its residual
        base = dict(lab_model) if lab_model is not None else simulate_like(lab, meas)
        rep = {n: residual_report(meas.time_of(n), meas.signals[n], base[n], _commands(meas), inputs_t=meas.t)
               for n in names}
        return FitResult({}, lab, rep, rep, 0 if lab_model is not None else 1, [], model=base)
    weight = residual_weights(meas, names, weighting)
    # a sensor offset enters the residual linearly: it is projected out (its best value for any
    # other parameters is the mean misfit of its signal -- variable projection, Golub & Pereyra
    # 1973), so the log-space search runs over the other parameters only
    offsets = {p: offset_signal(p) for p, _, _ in specs if offset_signal(p) is not None}
    for p, sig in offsets.items():
        if sig not in names:
            raise LabError("--fit", f"{p!r}: the data have no signal {sig!r} to fit its offset to.")
    nl = [sp for sp in specs if sp[0] not in offsets]
    paths = [p for p, _, _ in nl]
    # positive parameters are searched in log10 (their ranges span decades); a signed one (a
    # lower bound <= 0: a phase) as it is
    logs = np.array([lo > 0 for _, lo, _ in nl], dtype=bool)

    def to_x(v: np.ndarray) -> np.ndarray:
        v = np.asarray(v, dtype=float)
        return np.where(logs, np.log10(np.maximum(v, 1e-300)), v)

    def from_x(x: np.ndarray) -> np.ndarray:
        return np.where(logs, 10.0 ** np.where(logs, x, 0.0), x)

    lo = to_x([lo for _, lo, _ in nl])
    hi = to_x([hi for _, _, hi in nl])
    given = start or {}
    x0 = np.clip(to_x([given.get(p, get_param(lab, p)) for p in paths]), lo + 1e-9, hi - 1e-9)
    count = [0]
    failures: list[str] = []
    #: the steps of every point the search evaluated (its differences replay them)
    grids: dict[bytes, np.ndarray] = {}
    #: the outputs at every point the search evaluated, before the offsets' projection (a few
    #: hundred kB: the search runs at most ``max_evaluations`` simulations)
    kept: dict[bytes, dict[str, np.ndarray]] = {}
    #: the residual at every point evaluated (the Jacobian's differences start from it)
    residuals: dict[bytes, np.ndarray] = {}
    #: the points evaluated by a replay on the frozen ``grid``, and the count it did not carry
    frozen: set[bytes] = set()
    missed = [0]

    def project(model: dict[str, np.ndarray]) -> dict[str, float]:
        """Shift each offset signal by its mean misfit; the shifts [SI]."""
        shift = {}
        for p, sig in offsets.items():
            shift[p] = offset_estimate(meas.signals[sig], model[sig])[0]
            model[sig] = model[sig] + shift[p]
        return shift

    def lab_at(x: np.ndarray) -> Lab:
        return with_params(lab, dict(zip(paths, from_x(x).tolist(), strict=True)))

    def stacked(model: dict[str, np.ndarray]) -> np.ndarray:
        project(model)
        return np.concatenate([(model[n] - meas.signals[n]) * weight[n] for n in names])

    def resid(x: np.ndarray) -> np.ndarray:
        count[0] += 1
        key = np.asarray(x, dtype=float).tobytes()
        try:
            model = None
            if grid is not None:
                try:
                    model, steps = simulate_run(lab_at(x), meas, rtol, atol_scale, grid=grid)[0], grid
                    frozen.add(key)
                except ReplayError:     # a trial the frozen steps do not carry: its own adaptive run
                    model = None
                    missed[0] += 1
            if model is None:
                model, steps = simulate_run(lab_at(x), meas, rtol, atol_scale, record=True)
        except LabError as exc:     # a trial value the lab cannot run with: a large, counted residual
            failures.append(str(exc))
            return np.full(sum(meas.signals[n].size for n in names), 1e3)
        kept[key] = dict(model)
        if steps is not None:
            grids[key] = steps
        r = stacked(model)
        residuals[key] = r
        return r

    def replays(points: list[np.ndarray], steps: np.ndarray) -> list[np.ndarray]:
        """The residuals at ``points`` on ``steps`` (raises ReplayError where they do not carry one),
        on ``executor`` where given."""
        count[0] += len(points)
        jobs = [(lab_at(x), meas, rtol, atol_scale, steps) for x in points]
        runs = executor.map(_replay_job, jobs) if executor is not None and len(jobs) > 1 else map(_replay_job, jobs)
        return [stacked(m) for m in runs]

    def step_of(x: np.ndarray) -> np.ndarray:
        """The difference step at ``x`` (:data:`DIFF_STEP`, :data:`DIFF_SE_SHARE`)."""
        base = DIFF_STEP * np.where(logs, 1.0, np.maximum(1.0, np.abs(x)))
        return np.minimum(base, DIFF_SE_SHARE * se_known[0]) if se_known else base

    def differences(x: np.ndarray) -> np.ndarray:
        """Forward differences, the step :data:`DIFF_STEP` in the fit's coordinate (times max(1,
        |x|) for a signed one), backward where forward would leave the bounds; every run replayed on
        the steps of the run at ``x`` (the point itself too), so the differences carry what the
        parameters change and not what the step-size controller chose (:data:`FIT_RTOL`).  Where a
        replay fails, differences between adaptive runs."""
        x = np.asarray(x, dtype=float)
        f0 = residuals.get(x.tobytes())
        if f0 is None:
            f0 = resid(x)
        h = np.where(x >= 0, 1.0, -1.0) * step_of(x)
        points = []
        for i in range(x.size):
            xi = x.copy()
            xi[i] = x[i] + h[i]
            if not lo[i] <= xi[i] <= hi[i]:
                # backward where forward leaves the bounds (a search that ended at its upper bound);
                # where both would, to the farther bound
                back = x[i] - h[i]
                xi[i] = back if lo[i] <= back <= hi[i] else (hi[i] if hi[i] - x[i] >= x[i] - lo[i] else lo[i])
            points.append(xi)
        out = np.empty((f0.size, x.size))
        steps = grids.get(x.tobytes())
        if steps is not None:
            try:
                # the point itself replayed too, unless it is a replay on these steps already
                runs = replays(points if x.tobytes() in frozen else [x, *points], steps)
                g0 = f0 if x.tobytes() in frozen else runs.pop(0)
                for i, (xi, gi) in enumerate(zip(points, runs, strict=True)):
                    out[:, i] = (gi - g0) / (xi[i] - x[i])
                return out
            except ReplayError:
                pass
        for i, xi in enumerate(points):
            out[:, i] = (resid(xi) - f0) / (xi[i] - x[i])
        return out

    #: the search's Jacobian: differences at the start, then Broyden's rank-one update along each
    #: accepted step (:data:`BROYDEN`); (x, residual, J, whether J is differences) at the last
    #: point it was asked at
    last: list[Any] = []

    #: a warm start's Jacobian at the start (``warm``), where it is this fit's: same paths, same point
    warm_J = (np.asarray(warm["jac"], dtype=float) if warm is not None and warm.get("jac") is not None
              and list(warm["paths"]) == paths and np.allclose(warm["x"], x0, rtol=0.0, atol=1e-12) else None)

    def jac(x: np.ndarray, exact: bool = True) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if exact and last and last[3] and np.array_equal(last[0], x):
            return last[2]
        if warm_J is not None and not last and np.array_equal(x, x0):
            last[:] = [x.copy(), residuals[x.tobytes()], warm_J, True]
            return warm_J
        if exact or not BROYDEN or not last or x.tobytes() not in residuals:
            J, exact = differences(x), True
        else:
            x1, f1, J1, _ = last
            dx, df = x - x1, residuals[x.tobytes()] - f1
            J = J1 + np.outer(df - J1 @ dx, dx) / float(dx @ dx) if float(dx @ dx) > 0 else J1
            exact = False
        last[:] = [x.copy(), residuals[x.tobytes()], J, exact]
        return J

    #: the search's accepted points; the standard errors at the last (the HAC ones the intervals
    #: take, from the search's Jacobian) and whether its Gauss-Newton step there is within
    #: SETTLED_PROBE of them
    visited: list[np.ndarray] = []
    se_now: list[np.ndarray] = []
    #: the standard errors at the last accepted point (they cap the difference step)
    se_known: list[np.ndarray] = []
    near: list[bool] = [False]

    def settled(intermediate_result: Any) -> None:
        """Stop the search where the Gauss-Newton step from its accepted point moves every free
        parameter by less than :data:`STOP_SHARE` of its standard error: the optimum of a locally
        quadratic cost is that step away."""
        x = np.asarray(intermediate_result.x, dtype=float)
        visited.append(x.copy())
        se_now.clear()
        near[0] = False
        if not last or not np.array_equal(last[0], x):
            return
        J1, r1 = last[2], np.asarray(intermediate_result.fun, dtype=float)
        # the search's Newton step: its model Hessian (Gauss-Newton's, or BFGS-updated where the
        # residual stays large, :mod:`nonlinear.calibration.search`)
        H1, g1 = intermediate_result.hess, intermediate_result.grad
        try:
            cov1 = sandwich_covariance(J1, r1, time_groups(meas, names), x.size + len(offsets))
            step = np.linalg.solve(H1, -g1)
        except np.linalg.LinAlgError:
            return
        se = np.sqrt(np.maximum(np.diag(cov1), 0.0))
        # a parameter at an end of its range that the step would take beyond it is held there
        held = np.array([(bound_reached(float(x[i]), float(lo[i]), float(hi[i])) == "lower" and step[i] < 0)
                         or (bound_reached(float(x[i]), float(lo[i]), float(hi[i])) == "upper" and step[i] > 0)
                         for i in range(x.size)], dtype=bool)
        if held.any() and (~held).any():
            free = ~held
            step = np.zeros_like(step)
            try:
                step[free] = np.linalg.solve(H1[np.ix_(free, free)], -g1[free])
            except np.linalg.LinAlgError:
                return
        step[held] = 0.0
        if bic_tol is not None:
            # the fall of N ln RSS the quadratic model predicts for the step
            rss = float(r1 @ r1)
            fall = -2.0 * (float(g1 @ step) + 0.5 * float(step @ H1 @ step))
            if rss > 0 and 0.0 <= fall < rss and r1.size * math.log(rss / (rss - fall)) < bic_tol:
                raise StopIteration
            # nor does it go on where even GIVE_UP times the fall its model promises leaves the
            # residual above the lab's own (a candidate whose start is worse than the base and
            # that cannot earn its place: a BIC above the base's is never chosen)
            if rss_base is not None and rss - GIVE_UP * max(fall, 0.0) > rss_base:
                raise StopIteration
        # (a step below the difference step is below what forward differences resolve: their
        # gradient is the one half a step on, so the model's optimum is off by about that much)
        se_known[:] = [np.where(se > 0, se, np.inf)]
        tol = np.maximum(STOP_SHARE * se, step_of(x))
        se_now.append(tol)
        near[0] = bool(np.all(np.abs(step) < SETTLED_PROBE * tol))
        if np.all(np.abs(step) < tol):
            raise StopIteration

    def probe(x: np.ndarray) -> np.ndarray:
        """The search's residual.  Near its optimum (the Gauss-Newton step within
        :data:`SETTLED_PROBE` times :data:`STOP_SHARE` of a standard error), a trial within
        :data:`STOP_SHARE` of one of its last accepted point ends the search there
        (:class:`_Settled`): the trust region shrinking onto the optimum, each trial rejected by a
        cost change the integration's own error can make."""
        if (visited and se_now and near[0]
                and np.all(np.abs(np.asarray(x, dtype=float) - visited[-1]) < se_now[0])):
            raise _Settled
        return resid(x)

    base_model = dict(lab_model) if lab_model is not None else simulate_like(lab, meas)
    extra = 0 if lab_model is not None else 1       # simulations outside the search
    #: the lab's own residual sum of squares, the offsets projected: what a screening fit must beat
    rss_base = None if bic_tol is None else float(np.sum(stacked(dict(base_model)) ** 2))
    inputs = _commands(meas)
    before = {n: residual_report(meas.time_of(n), meas.signals[n], base_model[n], inputs, inputs_t=meas.t)
              for n in names}
    if paths:
        try:
            sol = hybrid_least_squares(probe, x0, jac, (lo, hi), max_nfev=max_evaluations, xtol=1e-6, ftol=1e-6,
                                       callback=settled)   # 1e-6 in log10: far below any interval
            x_best, r_best = sol.x, sol.fun
        except _Settled:
            x_best = visited[-1]
            r_best = residuals[x_best.tobytes()]
            sol = None
        # the intervals from differences at the optimum, as SciPy's own Jacobian gave them (the
        # search's Broyden one only steers it); a screening's from the search's own
        if not intervals and last and np.array_equal(last[0], x_best):
            J = last[2]
        else:
            J = (sol.jac if sol is not None and last and last[3] and np.array_equal(last[0], x_best)
                 else differences(x_best))
    else:       # offsets alone: projected in closed form, no search
        x_best, J, r_best = np.zeros(0), np.zeros((1, 0)), np.zeros(1)
    values = dict(zip(paths, from_x(x_best).tolist(), strict=True))
    # the outputs at the optimum: the search's own where it evaluated there (it returns the best
    # point it evaluated), else one simulation; the offsets then shift their signals
    if np.asarray(x_best, dtype=float).tobytes() in kept:
        model = dict(kept[np.asarray(x_best, dtype=float).tobytes()])
    else:
        model = simulate_like(with_params(lab, values), meas, rtol, atol_scale)
        extra += 1
    shift = project(model)
    best = with_params(lab, {**values, **{p: get_param(lab, p) + d for p, d in shift.items()}})
    after = {n: residual_report(meas.time_of(n), meas.signals[n], model[n], inputs, inputs_t=meas.t) for n in names}
    m, k = J.shape
    jtj = J.T @ J
    warnings = [f"{n} is on a time base of its own, not the main one; it does not drive the simulation (the "
                f"lab's command does)." for n in meas.signals if n.endswith(".command") and n in meas.times]
    cond = float(np.linalg.cond(jtj)) if k else 0.0
    try:
        cov = (sandwich_covariance(J, r_best, time_groups(meas, names), k + len(offsets)) if k
               else np.zeros((0, 0)))
    except np.linalg.LinAlgError:
        cov = np.full((k, k), np.inf)
    def value_of(xc: float, i: int) -> float:
        # (the exponent held inside a float's range: an unidentifiable one's sd can be huge)
        return float(10 ** min(max(xc, -300.0), 300.0)) if logs[i] else float(xc)

    # the local intervals checked against the cost where they may be false (:func:`profile_interval`):
    # a parameter on a ridge with another, or a precharge fitted with its gas volume
    flags = profile_flags(paths, cov, _ridge_pairs(lab, paths)) if profile and intervals and k else {}
    profiles: dict[int, dict[str, Any]] = {}
    undetermined: set[str] = set()
    for i, why in flags.items():
        if (bound_reached(float(x_best[i]), float(lo[i]), float(hi[i])) or not np.isfinite(cov[i, i])
                or cov[i, i] <= 0):
            continue        # at an end of its range (warned below), or no interval to check
        try:
            profiles[i] = {**profile_interval(resid, x_best, r_best, J, cov, i, lo, hi), "why": why}
        except np.linalg.LinAlgError:
            continue
    params = {}
    for i, p in enumerate(paths):
        sd = math.sqrt(cov[i, i]) if np.isfinite(cov[i, i]) and cov[i, i] >= 0 else math.inf
        xi = float(x_best[i])
        lo95, hi95 = value_of(xi - 1.96 * sd, i), value_of(xi + 1.96 * sd, i)
        params[p] = {"value": float(from_x(x_best)[i]), "ci95": [float(lo95), float(hi95)],
                     "initial": float(get_param(lab, p)), "unit": param_decl(p).unit,
                     # which end of its range a fit ended at ("" for neither)
                     "at_bound": bound_reached(float(x_best[i]), float(lo[i]), float(hi[i])),
                     # False where the profile shows the data cannot size it within its fit range
                     "determined": True}
        if i in profiles:
            pr = profiles[i]
            a, b = value_of(pr["ci"][0], i), value_of(pr["ci"][1], i)
            if pr["drop"] > 1.0:
                warnings.append(f"the fit stopped short of its optimum: {p} held on its profile gives a cost "
                                f"lower by {pr['drop']:.2g} times the rise a 95 % interval needs; the values and "
                                f"intervals are the search's last point's (raise its evaluations).")
            params[p]["profile"] = {"local_ci95": [float(lo95), float(hi95)], "ci95": [a, b],
                                    "determined": list(pr["determined"]), "needed_rise": pr["needed"],
                                    "points": [[value_of(xc, i), q] for xc, q in pr["points"]],
                                    "simulations": pr["simulations"],
                                    "why": pr["why"]}
            if not all(pr["determined"]) or any(pr["widened"]):
                params[p]["ci95"] = [a, b]
                text = _profile_warning(p, best, meas, pr, (lo95, hi95), (a, b))
                warnings.append(text)
                if not all(pr["determined"]):
                    params[p]["determined"] = False
                    params[p]["not_determined"] = text
                    undetermined.add(p)
                    continue
                lo95, hi95 = a, b
        if not math.isfinite(sd) or (hi95 / lo95 > 10 if logs[i] else hi95 - lo95 > math.pi):
            warnings.append(f"{p} is not identifiable from these data (95 % interval "
                            f"{lo95:.3g} .. {hi95:.3g} {param_decl(p).unit}).")
        if params[p]["at_bound"]:
            warnings.append(f"{p} ended at the edge of its range; widen it.")
    for p, sig in offsets.items():
        value = get_param(best, p)
        sd = offset_estimate(meas.signals[sig], model[sig])[1]
        params[p] = {"value": value, "ci95": [value - 1.96 * sd, value + 1.96 * sd], "initial": get_param(lab, p),
                     "unit": param_unit(p), "at_bound": ""}
    # (a precharge found not determined says why in its own sentence)
    warnings += _gas_ridge_warnings(best, meas, {p: v for p, v in params.items() if p not in undetermined})
    if failures:
        warnings.append(f"{len(failures)} trial value(s) could not be simulated, e.g.: {failures[0]}")
    if cond > 1e10:
        warnings.append(f"the parameters are nearly interchangeable in these data (condition number {cond:.2g}).")
    curvature = ({"paths": list(paths), "x": np.asarray(x_best, dtype=float).copy(), "logs": logs.copy(),
                  "jtj": jtj, "rss": float(np.asarray(r_best) @ np.asarray(r_best)),
                  "jac": J if intervals else None} if paths else None)
    return FitResult(params, best, before, after, count[0] + extra, warnings, model=model, fallbacks=missed[0],
                     curvature=curvature)
