"""A library of physical effects the base model may lack, and the loop that finds them.

Each effect names itself, says where in a lab it can sit (every loadframe, every accumulator,
the pump, the oil), and the parameter(s) it adds with their plausible range -- the PySINDy
pattern: a new effect is one small class.  Its *residual signature* is the change it makes to the
model's outputs: the sensitivity of the simulated signals to its parameter, computed by one extra
simulation.  The loop (:func:`trace`):

1. rank every placed candidate by how well its signature lines up with the current residual
   (cosine of the angle between the scaled residual and the scaled sensitivity);
2. *screen* the best few: fit each alone (:func:`nonlinear.calibration.fit.fit`), the effects
   accepted so far held at their values, every run replayed on the steps of one run of the current
   lab at the loose :data:`SCREEN_RTOL` (a smooth, cheap cost);
3. choose the one that lowers the Bayesian information criterion
   ``BIC = N ln(RSS / N) + k ln N`` the most, if any does by more than ``BIC_MARGIN``, and
   *confirm* it: a joint fit of it with every effect accepted so far, with its intervals and
   profiles, on the round's frozen steps (its BIC judged against the base's on the same steps:
   the loose tolerance's integration error is common to every run on one grid).  It is accepted
   if the joint fit bears the choice out (it still earns ``BIC_MARGIN``, is not pinned, is sized);
   else it is set aside and the next one chosen.  Others that
   come within ``BIC_ALIKE`` of it are recorded as its *alternatives*, one finding with several
   readings (the data cannot tell them apart: a gas precharge and a polytropic exponent, say, or,
   on weaker data, Coulomb and viscous friction against a sine).  Of such a finding's readings,
   physics names the first (:func:`choose`): one inside the range its prior expects (or with no
   prior) before one outside it, the lower BIC among equals -- the others stay readings of the
   same finding, each with the reason it is less likely.  Where no reading within ``BIC_ALIKE`` of
   the best is inside its prior, none of them is accepted: each is a warning that it stands in for
   something the model lacks (an exponent of 1.5 where an ideal gas reaches 1.4), and the others
   compete.  A candidate
   whose fit's profile shows the data cannot size it is not accepted either
   (:func:`nonlinear.calibration.fit.profile_interval`).  A candidate whose fitted value ends at
   an end of its fit range (:func:`nonlinear.calibration.fit.bound_reached`) is never accepted:
   it stands in for something larger than that effect; nor is one whose 95 % interval spans more
   than a factor :data:`INTERVAL_FACTOR` (the data cannot tell its size).  Both are reported as
   warnings (``TraceResult.warnings``);
4. drop an earlier effect the new one makes redundant (backward step), and try each earlier one
   replaced by the runners-up of its own round that came close to it (:data:`SWAP_SHARE`; swap
   step: a close pair can be chosen wrongly), each screened on the frozen steps of the joint
   optimum and the best confirmed on them -- but not one the joint fit's quadratic cost model
   (:func:`drop_rise`) says costs more than :data:`PREDICTED_SKIP` BIC points;
   an accepted effect's other readings are not sought again as effects of their own;
5. refit the lab with them and repeat, until every residual is white *and* unbiased (its mean
   within a HAC t-test of zero, :func:`nonlinear.calibration.covariance.mean_test`: the whiteness
   test removes the mean, so a constant bias passed as white) or no candidate earns its place;
6. fit every accepted effect jointly once more, at the fit's own tolerance
   (:data:`nonlinear.calibration.fit.FIT_RTOL`), from where the rounds ended: the answer's values,
   intervals and profiles (``TraceResult.polish``).  The loose tolerance's integration error is
   common to the runs it compares, but it biases the values themselves: without this fit, on
   tests/test_effects.py's synthetic cases a Coulomb friction came out 2501.1 N with an interval
   excluding its 2500, a pump ripple's amplitude 0.014 against 0.05, a position offset 1.1 um off;
   on the outside two-frame recording it moves every value by less than 0.06 of its standard
   error, for 12 simulations.  A lab whose frozen steps do not carry its trials (the ZeMA rig) runs
   every round's joint fits at that tolerance instead, and needs none.

Priors.  An effect's fit range (``lower .. upper``) is where the data may pull it; its
``plausible`` range is where physics expects it, with the reason (``prior``):

* a gas precharge: at most 1.1 of the lab's label value -- a precharge falls over time (the
  bladder's nitrogen permeates and leaks) and reads above its label only by the gas being warmer
  than at filling (50 degC oil against a 20 degC fill: 323/293);
* the polytropic exponent: 1.0-1.4, isothermal to the adiabatic ``c_p/c_v = 7/5`` of an ideal
  diatomic gas.  Real nitrogen's isentropic exponent ``rho c^2 / p`` is higher: 1.73, 1.79 and
  1.86 at 150, 170 and 190 bar and 40 degC (the Span et al. 2000 equation of state, as CoolProp
  evaluates it; Pourmovahed & Otis 1990 treat the gas as real for that reason), but the model's
  gas is ideal, so an n above 1.4 is the model wanting something else (gas heat transfer, a
  compliance), not a property of the gas; the fit range stays 1.0-1.7;
* the oil's bulk modulus: 1.0-2.0 GPa, a mineral oil with its usual air content;
* the gas's heat transfer (the thermal time-constant model of
  :mod:`linhydro.components.accumulator`, its time constant free over 0.5-100 s, the gas's
  exponent then an outcome of speed: 1 slow, 1.4 fast) has no prior beyond its fit range, nor
  do the other effects.  The exponent is not sought where a thermal time constant is set.

Sensor offsets take no search: each is its signal's mean misfit, and its BIC gain is known in
closed form, so every offset that earns its place is taken before each round's ranking and once
more at the end (each recorded as a round of its own), without using up the rounds the physical
effects need.  An offset earns its place on its own signal with the HAC variance of its mean
(BIC change ``-t^2 + ln N``, ``t`` the mean's HAC t statistic): on a coloured residual a BIC that
counts every sample as independent would take a slow wander for a bias.  A bias
left where the library has no offset (or none earns its place) is named in ``unexplained``.

Effects here are changes of declared component parameters the lab file left at their defaults
(internal leakage, spool bandwidth, null opening, overlap, friction, gas precharge, polytropic
exponent and heat transfer, the oil's bulk modulus, entrained air, a line's wall compliance, compensator gains, a
fixed pump's leakage) and
of the transducers that record each signal (lag, delay: :mod:`linhydro.transducer`, a
``[[transducer]]`` added where the lab has none; opt-in, :data:`SENSOR_EFFECTS`).  The seals'
Coulomb and Stribeck friction, a specimen's stiffness and the pump compensator's lag and
stroking-rate limit are kernel terms of both models (:func:`linhydro.components.loadframe.friction_force`,
:class:`linhydro.components.pump.Pump`).  A sensor offset is signed: :func:`nonlinear.calibration.fit.fit`
projects it out of the least squares.  A pump's flow ripple (:mod:`linhydro.components.pump_ripple`)
is placed where the lab declares its frequency (``[hpu] ripple_frequency``: pistons times shaft
speed, which the lab's engineer knows) and fitted with its phase: it is ranked by the residual's
projection on the signatures at two phases a quarter period apart (the small ripple's response is
linear in its sine and cosine parts), and its fit starts from that projection's amplitude and
phase.  A line's frequency-dependent friction (:func:`linhydro.lines.unsteady_friction_drop`)
is a weight on Zielke's laminar unsteady friction, sought in every line.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from linhydro.components.registry import components_of, kind_named
from linhydro.errors import LabError
from linhydro.lab import Lab
from linhydro.transducer import path_name
from nonlinear.calibration.covariance import mean_test
from nonlinear.calibration.data import Measurements
from nonlinear.calibration.fit import (
    FIT_ATOL_SCALE,
    FIT_RTOL,
    FitResult,
    _scales,
    fit,
    offset_estimate,
    offset_signal,
    param_unit,
    simulate_like,
    simulate_run,
)
from nonlinear.calibration.paths import declared, get_param, with_params
from nonlinear.calibration.reduce import AIR_PATH, REDUCE_SHARE, without_released_air
from nonlinear.calibration.residuals import whiteness
from nonlinear.model import ReplayError

__all__ = ["Effect", "Candidate", "LIBRARY", "SENSOR_EFFECTS", "candidates", "trace", "TraceResult", "bic",
           "BIC_MARGIN", "BIC_ALIKE", "INTERVAL_FACTOR", "unbounded", "implausible", "choose", "known", "drop_rise",
           "PREDICTED_SKIP"]

#: an effect is accepted when it lowers the BIC by more than this (Kass & Raftery 1995: a BIC
#: difference above 10 is "very strong" evidence)
BIC_MARGIN = 10.0
#: candidates within this many BIC points of the accepted one are one finding with several readings:
#: below 6 the evidence for one over the other is at most "positive" (Kass & Raftery 1995: 2-6
#: positive, 6-10 strong), i.e. a posterior odds below 20:1 -- not enough to name one cause to a
#: maintenance engineer.  (The i.i.d. BIC overstates every difference on a coloured residual, so
#: 6 is a floor: readings further apart may still be confounded.)
BIC_ALIKE = 6.0


@dataclass(frozen=True)
class Effect:
    """One kind of physical effect: where it sits, the parameter it adds, its plausible range."""

    name: str
    description: str
    section: str            # a registered kind's table (registry.KINDS), "fluid", "hose" (a hose line) or "transducer"
    param: str
    lower: float
    upper: float
    factor: float           # signature trial: the current value times this ...
    absolute: float = 0.0   # ... or this value where the lab has the parameter at zero (absent)
    requires: str = ""      # a parameter of the same component that must be non-zero for it to act
    additive: bool = False  # the trial is the current value plus ``absolute`` (a signed parameter)
    companion: str = ""     # a phase of the same component fitted with it (a periodic source)
    companion_bounds: tuple[float, float] = (-4 * math.pi, 4 * math.pi)
    #: the range physics expects its value in (inside the fit range ``lower .. upper``, which is what
    #: the data may pull it to); ``None``: no prior beyond the fit range (module docstring, "Priors")
    plausible: tuple[float, float] | None = None
    relative: bool = False  # ``plausible`` is a ratio to the lab's (label) value
    prior: str = ""         # why, with its source: said when a value falls outside ``plausible``
    absent_with: str = ""   # a parameter of the same component that, non-zero, takes its place

    def plausible_range(self, lab: Lab, path: str) -> tuple[float, float] | None:
        """``plausible`` in SI at ``path`` of ``lab`` (a relative one times the lab's label value)."""
        if self.plausible is None:
            return None
        if not self.relative:
            return self.plausible
        from nonlinear.calibration.findings import label_value

        ref = label_value(lab, path)
        return (self.plausible[0] * ref, self.plausible[1] * ref)

    def places(self, lab: Lab, signals: list[str] | None = None) -> list[str]:
        """Parameter paths where this effect can sit in ``lab`` (components that declare it; a
        transducer effect at every measured signal of ``signals``)."""
        if self.section == "transducer":
            return [f"transducer.{path_name(s)}.{self.param}" for s in (signals or []) if not s.endswith(".command")]
        if self.section == "hose":       # a hose's wall is uncertain; a hardline's steel wall is not
            paths = [f"line.{ln.name}.{self.param}" for ln in lab.lines if ln.kind == "hose"]
        elif self.section in ("hpu", "fluid"):      # the lab's single tables
            paths = [f"{self.section}.{self.param}"]
        else:           # every component of the kind, on the pressure side (a return line's is not placed)
            paths = [f"{self.section}.{c.name}.{self.param}" for c in components_of(lab, kind_named(self.section))
                     if getattr(c, "side", "pressure") == "pressure"]
        paths = [p for p in paths if declared(lab, p)]
        if self.requires:
            paths = [p for p in paths if get_param(lab, f"{p.rsplit('.', 1)[0]}.{self.requires}") > 0]
        if self.absent_with:
            paths = [p for p in paths if not get_param(lab, f"{p.rsplit('.', 1)[0]}.{self.absent_with}") > 0]
        return paths


LIBRARY: tuple[Effect, ...] = (
    Effect("internal leakage", "leakage across the piston seal", "loadframe", "leakage_coefficient",
           1e-14, 1e-10, 3.0, 3e-12),
    Effect("spool dynamics", "first-order servovalve spool lag", "loadframe", "valve_bandwidth", 5.0, 1000.0,
           0.5, 60.0),
    Effect("valve underlap", "null opening of the lands (underlap / worn edges)", "loadframe",
           "valve_null_opening", 1e-4, 0.1, 4.0, 0.02),
    Effect("valve overlap", "overlapped lands: a deadband of the spool around null", "loadframe", "valve_overlap",
           1e-4, 0.2, 2.0, 0.01),
    Effect("actuator friction", "viscous friction of the seals", "loadframe", "viscous_friction", 10.0, 1e5, 2.0),
    Effect("Coulomb friction", "dry (Coulomb) friction of the seals", "loadframe", "coulomb_friction", 1.0, 2e4,
           2.0, 200.0),
    Effect("Stribeck friction", "breakaway friction above the Coulomb level at low speed (Stribeck)", "loadframe",
           "stribeck_friction", 1.0, 2e4, 2.0, 200.0),
    Effect("specimen stiffness", "a stiff specimen (or fixture) the actuator works against", "loadframe",
           "specimen_stiffness", 1e3, 1e9, 3.0, 1e6),
    Effect("gas precharge", "accumulator precharge different from its label", "accumulator", "precharge",
           1e5, 3e7, 1.3, plausible=(0.0, 1.1), relative=True,
           prior="a precharge falls over time (nitrogen permeates the bladder and leaks at the valve) and "
                 "rises above its label only as far as the gas is warmer than when it was filled (oil at "
                 "50 degC, filled at 20 degC: 323/293 = 1.10 of the label)"),
    Effect("gas thermal behaviour", "polytropic exponent of the accumulator gas", "accumulator",
           "polytropic_exponent", 1.0, 1.7, 1.15, plausible=(1.0, 1.4), absent_with="thermal_time_constant",
           prior="the model's gas is ideal nitrogen, whose exponent lies between isothermal (1) and "
                 "adiabatic (c_p/c_v = 7/5 for a diatomic gas); real nitrogen's isentropic exponent is higher "
                 "(1.73-1.86 at 150-190 bar and 40 degC, Span et al. 2000), but a real-gas law is not in the "
                 "model"),
    # the thermal time-constant model (linhydro.components.accumulator): the exponent becomes an
    # outcome of how fast the gas is worked (1 slow, 1.4 fast).  The range 0.5-100 s is an assumed
    # one, not a correlation's: Pourmovahed & Otis's needs the gas's Rayleigh number and the shell's
    # shape, which a lab file does not give
    Effect("gas heat transfer", "heat exchanged by the accumulator's gas with its shell: its thermal time "
           "constant (Pourmovahed & Otis 1990), the gas isothermal when slow, adiabatic when fast",
           "accumulator", "thermal_time_constant", 0.5, 100.0, 2.0, 5.0),
    Effect("oil bulk modulus", "the oil's own bulk modulus other than the lab file's (grade, temperature, "
           "or compliance the lab file leaves out)", "fluid", "bulk_modulus", 2e8, 2.5e9, 0.7,
           plausible=(1.0e9, 2.0e9),
           prior="a mineral oil's effective bulk modulus with its usual air content is 1.0-2.0 GPa; below "
                 "that it stands in for a compliance the lab file lacks"),
    # up to 5 % of free air at atmospheric pressure (there the oil is then a foam of 3 MPa modulus);
    # on the ZeMA rig, whose low-pressure section the lab file gives an assumed 1 L, a 20 % bound
    # let the loop take 20 % (pinned) for compliance the model lacks, and then misread a lower
    # precharge as a higher one on another cycle
    Effect("entrained air", "undissolved air in the oil: an effective bulk modulus that falls with pressure "
           "(its volume fraction at atmospheric pressure)", "fluid", "entrained_air", 1e-4, 0.05, 2.0, 0.005),
    Effect("hose wall compliance", "a hose's wall more compliant than the lab file says: its effective wall "
           "bulk modulus", "hose", "wall_bulk_modulus", 5e7, 1e12, 0.5, 1e9),
    Effect("frequency-dependent line friction", "a line's unsteady (frequency-dependent) wall friction other "
           "than the lab file's, Zielke's laminar weighting function (Trikha's form): its weight, 1 = the laminar "
           "theory (the default), 0 = steady friction", "line",
           "unsteady_friction", 0.01, 3.0, 2.0, 1.0),
    Effect("compensator gain", "pump compensator proportional gain", "hpu", "kp", 1e-12, 1e-7, 1.5),
    Effect("compensator lag", "the pump compensator's first-order response (swashplate lag)", "hpu",
           "response_time", 1e-4, 0.5, 2.0, 0.02),
    Effect("compensator delay", "a dead time in the pump compensator (pilot stage, sensing line); placed once "
           "the compensator has a lag", "hpu", "compensator_delay", 1e-4, 0.2, 2.0, 0.005, requires="response_time"),
    Effect("compensator rate limit", "the pump's stroking-rate limit (time from zero to full flow); placed once "
           "the compensator has a lag", "hpu", "stroke_time", 1e-3, 5.0, 0.5, 0.1, requires="response_time"),
    Effect("pump flow ripple", "the pistons' flow ripple at the pump's declared ripple frequency (its amplitude "
           "as a share of the delivery, fitted with its phase)", "hpu", "flow_ripple", 1e-4, 0.5, 2.0, 0.01,
           requires="ripple_frequency", companion="ripple_phase"),
    Effect("pump leakage", "internal leakage of a fixed-displacement pump (flow lost in proportion to pressure)",
           "hpu", "leak_coefficient", 1e-14, 1e-10, 3.0, 1e-12),
    # signed and linear: not ranked or searched but taken in closed form (trace's offset step;
    # nonlinear.calibration.fit.fit projects it out), so its bounds and trial values are unused
    Effect("sensor offset", "a constant offset of a transducer (zero error)", "transducer", "offset", -math.inf,
           math.inf, 1.0, 1.0, additive=True),
)

#: Effects of the transducers rather than the hydraulics; opt-in (``library=LIBRARY + SENSOR_EFFECTS``,
#: ``linhydro calibrate --sensors``): in the default search a transducer lag absorbs part of a
#: physical misfit (a wrong bulk modulus leaves a phase error a lag half explains) and the greedy
#: forward search then goes astray on two hidden physical effects.
SENSOR_EFFECTS: tuple[Effect, ...] = (
    Effect("sensor lag", "first-order lag of a transducer and its filter", "transducer", "lag", 1e-4, 1.0, 2.0,
           0.01),
    Effect("sensor delay", "dead time of a recording (sampling, a slow bus)", "transducer", "delay", 1e-4, 0.5,
           2.0, 0.005),
)


@dataclass(frozen=True)
class Candidate:
    """An effect placed at one parameter path."""

    effect: Effect
    path: str

    def bounds(self) -> tuple[float, float]:
        """Fit range in SI."""
        return self.effect.lower, self.effect.upper

    def trial(self, lab: Lab) -> float:
        """The value the signature is taken at: current x times the effect's factor, or its
        absolute trial value where the lab has the parameter at zero."""
        x = get_param(lab, self.path)
        if self.effect.additive:
            return x + self.effect.absolute
        return x * self.effect.factor if x != 0 and math.isfinite(x) else self.effect.absolute

    @property
    def companion_path(self) -> str:
        """The companion parameter's path ("" for none)."""
        return f"{self.path.rsplit('.', 1)[0]}.{self.effect.companion}" if self.effect.companion else ""

    def specs(self) -> list[tuple[str, float, float]]:
        """What a fit of it adjusts: (path, lower, upper), its companion's too."""
        out = [(self.path, *self.bounds())]
        if self.companion_path:
            out.append((self.companion_path, *self.effect.companion_bounds))
        return out

    def start(self, lab: Lab) -> float:
        """Where a fit of it starts: its value in ``lab``, or the trial value where the effect is
        absent there (a zero, or a rigid wall's infinite modulus), whose signature the search
        can see."""
        x = get_param(lab, self.path)
        return x if x != 0 and math.isfinite(x) else self.trial(lab)


def candidates(lab: Lab, library: tuple[Effect, ...] = LIBRARY, signals: list[str] | None = None) -> list[Candidate]:
    """Every effect at every place it can sit (transducer effects at the measured ``signals``), but
    the parameters the lab file's ``[calibration] known`` list holds as they are (:func:`known`)."""
    held = known(lab)
    return [Candidate(e, p) for e in library for p in e.places(lab, signals) if p not in held]


def known(lab: Lab) -> set[str]:
    """The lab file's ``[calibration] known`` paths: measured, or known not to change, so not traced.

    Raises
    ------
    LabError
        A path that names no parameter of the lab.
    """
    out = set()
    for path in (lab.raw or {}).get("calibration", {}).get("known", []):
        try:
            get_param(lab, path)
        except LabError as exc:
            raise LabError("calibration.known", f"{path!r}: {exc.message}") from None
        out.add(path)
    return out


def _stack(meas: Measurements, model: dict[str, np.ndarray], names: list[str], scales: dict[str, float]) -> np.ndarray:
    return np.concatenate([(meas.signals[n] - model[n]) / scales[n] for n in names])


def bic(rss: float, n: int, k: int) -> float:
    """Bayesian information criterion of a Gaussian least-squares fit."""
    return n * math.log(max(rss, 1e-300) / n) + k * math.log(n)


#: an effect's 95 % interval wider than this factor (hi/lo), or reaching zero or infinity, says the
#: data cannot tell its size: a warning, never an accepted answer (a valve overlap of 4e-7 .. 78,000
#: was accepted once)
INTERVAL_FACTOR = 10.0

#: a runner-up of a round is tried in the accepted effect's place by later swap steps where its
#: screening fit lowered the BIC by at least this share of what the accepted one's did (a close
#: pair, which the greedy choice can take the wrong way round); on the outside two-frame recording
#: every runner-up was tried before, 386 of round 4's 655 simulations, none of them taken
SWAP_SHARE = 0.5

#: further batches of ``top`` ranked candidates a round fits when every one that earned its place
#: was a warning (pinned, unbounded, implausible, not determined): on the datasheet lab a
#: precharge 20 % below its label ranked fifth, behind a polytropic exponent and a heat-transfer
#: time constant that both ran to their range's end, and the round stopped without trying it
MORE_BATCHES = 1

#: ... and a round screens its next batch before it confirms anything where a candidate it cannot
#: accept (pinned, unsized, outside its prior) lowered the BIC by more than this many times what the
#: best acceptable one did: that one is then likely a small effect taking up part of a larger
#: misfit, and the larger one's cause ranked lower.  On the outside two-frame recording's fourth
#: round a spool bandwidth (BIC -508) was confirmed first, beside a polytropic exponent of 1.49
#: (-4195, outside an ideal gas's 1-1.4); its joint fit came out unsized (35 simulations), and the
#: precharge (-4207) ranked fifth
MORE_SHARE = 2.0


def unbounded(ci95: tuple[float, float] | list[float]) -> bool:
    """Whether a positive parameter's 95 % interval is too wide to size it (:data:`INTERVAL_FACTOR`)."""
    lo, hi = float(ci95[0]), float(ci95[1])
    return not (math.isfinite(lo) and math.isfinite(hi)) or lo <= 0 or hi / lo > INTERVAL_FACTOR


def implausible(c: Candidate, value: float, lab: Lab) -> str:
    """Why ``value`` of candidate ``c`` is outside the range physics expects ("" if inside or none)."""
    rng = c.effect.plausible_range(lab, c.path)
    if rng is None or rng[0] <= value <= rng[1]:
        return ""
    unit = param_unit(c.path)
    lo, hi = (f"{x:.3g}" for x in rng)
    return f"outside the {lo}-{hi}{' ' + unit if unit else ''} physics expects: {c.effect.prior}"


def choose(rows: list[tuple[Candidate, dict[str, Any]]], bic_now: float, lab: Lab
           ) -> tuple[tuple[Candidate, dict[str, Any]] | None, list[dict[str, Any]], list[str]]:
    """The effect a round accepts among its fitted candidates, the readings alike to it, and warnings.

    ``rows`` pair each candidate with its fit's row (``value``, ``ci95``, ``at_bound``, ``bic``, and
    ``determined``: False where the fit's profile found the data cannot size it,
    :func:`nonlinear.calibration.fit.profile_interval`).  A candidate earns its place if it lowers
    the BIC below ``bic_now - BIC_MARGIN``; one pinned at an end of its fit range, or whose interval
    cannot size it (:func:`unbounded`, or not determined), is a warning instead, never the answer.
    Of those that earn it, the ones within :data:`BIC_ALIKE` of the best are one finding: the data
    cannot tell them apart, so physics names it -- the first by (outside its plausible range
    (:func:`implausible`), BIC): a reading inside the range physics expects (or with no prior) comes
    before one outside it, and among equals the lower BIC.  Each other reading is returned with its
    ``implausible`` reason ("" for none).  (On ZeMA cycle 1921 the exponent 1.49, outside an ideal
    gas's 1.0-1.4, had the lower BIC; the precharge 121 bar, down from its lab's 130, is named.)
    Where every reading within :data:`BIC_ALIKE` of the best lies outside its prior, none is the
    answer: each is a warning ("the data point to it, outside the 1-1.4 physics expects (...); not
    accepted: it stands in for something the model lacks"), and the candidates left compete the
    same way, as they do beside a pinned one.
    """
    warnings, ok = [], []
    for c, t in rows:
        if t["bic"] >= bic_now - BIC_MARGIN:
            continue
        if t["at_bound"]:
            warnings.append(_at_bound_warning(c, t))
        elif unbounded(t["ci95"]) or t.get("determined", True) is False:
            warnings.append(_unbounded_warning(c, t))
        else:
            ok.append((c, t))
    while ok:
        best = min(t["bic"] for _, t in ok)
        alike = [(implausible(c, t["value"], lab), c, t) for c, t in ok if t["bic"] < best + BIC_ALIKE]
        alike.sort(key=lambda x: (bool(x[0]), x[2]["bic"]))
        if not alike[0][0]:         # a reading physics expects: it names the finding
            _, c, t = alike[0]
            readings = [{**{k: r[k] for k in ("effect", "path", "value", "ci95", "bic")}, "implausible": why}
                        for why, _, r in alike[1:]]
            return (c, t), readings, warnings
        # every reading the data cannot tell from the best lies outside its prior: none is the answer
        # (each stands in for something the model lacks), and the candidates left compete, as beside
        # a pinned one.  (With two effects hidden, a precharge and a slow spool, the first round's
        # best is a bulk modulus of 0.35 GPa standing in for both; the precharge is taken instead, and
        # the spool next.)
        warnings += [_implausible_warning(c, t, lab) for _, c, t in alike]
        ok = [(c, t) for c, t in ok if all(c is not a for _, a, _ in alike)]
    return None, [], warnings


@dataclass
class TraceResult:
    """What the loop found."""

    accepted: list[dict[str, Any]] = field(default_factory=list)
    rounds: list[dict[str, Any]] = field(default_factory=list)
    lab: Lab | None = None
    unexplained: dict[str, Any] | None = None
    warnings: list[str] = field(default_factory=list)     # candidates not accepted because at a bound
    simulations: int = 0        # every simulation the loop ran, in this process and the workers
    #: the final joint fit at the fit's own tolerance, where the rounds' ran on frozen steps (module
    #: docstring, step 6): its simulations, BIC, wall seconds and each value's move ``[before, after]``; empty
    #: where there was none
    polish: dict[str, Any] = field(default_factory=dict)
    #: the final lab's outputs at the measured times (``lab``'s :func:`simulate_like`, at the
    #: fit's own tolerance where any effect was accepted; the lab's own where none was)
    model: dict[str, np.ndarray] | None = None
    #: whether the rounds ran without the released air (:func:`nonlinear.calibration.reduce.without_released_air`'s
    #: check: the lab's fraction, each fitted signal's change as a share of its noise, and ``share_fitted``
    #: at the fitted values); None where the lab has no released air
    reduced: dict[str, Any] | None = None


#: the integrator's tolerances of a round's *screening* (``simulate_like``'s ``rtol``, ``atol_scale``):
#: its signatures and screening fits.  The current lab is run once at them, its steps recorded, and
#: every run of the round's screening is replayed on those steps (:data:`nonlinear.radau.REPLAY`):
#: a signature's difference from the base is then what the trial value changes, free of the
#: step-size controller's choices, and a screening fit's cost is a smooth function of its
#: parameter.  Measured on benchmarks/labs/outside_two_frames.toml (``python
#: benchmarks/bench_replay.py``): at rtol 1e-4, atol_scale 1 the outputs' integration error is
#: 12-21 Pa rms against spreads of 1-2 bar, and a replayed difference is off by 2e-4 of itself (6 %
#: between adaptive runs), in 3.7 times fewer steps than at rtol 1e-5 (0.7 s against 2.3 s for
#: 10 s of that lab).  (Before the replay the signatures ran at rtol 1e-5, where a 1e-3 (log10)
#: difference between adaptive runs was off by 1.2-15 times itself.)  The rounds' joint fits run on
#: frozen steps at it too; the answer is refitted once at the fit's own tolerance
#: (:data:`nonlinear.calibration.fit.FIT_RTOL`; module docstring, step 6).
SCREEN_RTOL = 1e-4
SCREEN_ATOL_SCALE = 1.0
#: a screening fit stops where its Newton step would lower the BIC by less than this
#: (:func:`nonlinear.calibration.fit.fit`'s ``bic_tol``; its own standard-error rule,
#: :data:`nonlinear.calibration.fit.STOP_SHARE`, still stops it where that comes first).  A
#: screening's BIC only ranks the candidates and picks the one to confirm, against margins of
#: :data:`BIC_ALIKE` and :data:`BIC_MARGIN`; the confirming joint fit goes to the optimum.  On the
#: outside two-frame recording the last accepted steps of a precharge's screening fit gained 21, 3
#: and 0.02 BIC points, each for a step and its differences: 2 of its 9 simulations.
SCREEN_BIC_TOL = 2.0


def _signature_job(args: tuple) -> np.ndarray | None:
    current, meas, values, names, scales, grid = args
    lab = with_params(current, values) if values else current
    try:
        try:
            trial, _ = simulate_run(lab, meas, rtol=SCREEN_RTOL, atol_scale=SCREEN_ATOL_SCALE, grid=grid)
        except ReplayError:     # the trial moved the lab too far for the base's steps
            trial = simulate_like(lab, meas, rtol=SCREEN_RTOL, atol_scale=SCREEN_ATOL_SCALE)
    except Exception:  # noqa: BLE001 - a trial value the lab refuses ranks last
        return None
    return _stack(meas, trial, names, scales)


def _screen_job(args: tuple) -> tuple[FitResult, float]:
    """A screening fit (:func:`nonlinear.calibration.fit.fit` on the frozen steps ``grid`` at
    :data:`SCREEN_RTOL`, or at the fit's own tolerance where ``grid`` is None; intervals from its
    search's own Jacobian) and its BIC with ``k`` parameters (the ones held count: they were fitted
    to these data)."""
    lab, meas, specs, names, n, k, weighting, scales, start, lab_model, grid = args
    res = _frozen_fit(lab, meas, specs, start, weighting, None, (lab_model, grid), intervals=False)
    e2 = _stack(meas, res.model, names, scales)
    return res, bic(float(e2 @ e2), n, k)


def _row(c: Candidate, res: FitResult, score: float | None, b: float, lab: Lab) -> dict[str, Any]:
    """A fitted candidate's record in a round (its value, interval, BIC and the flags :func:`choose` reads)."""
    v = res.params[c.path]
    row = {"effect": c.effect.name, "path": c.path, "score": score, "bic": b, "value": v["value"],
           "ci95": v["ci95"], "at_bound": v["at_bound"], "evaluations": res.evaluations,
           "unbounded": unbounded(v["ci95"]), "determined": v.get("determined", True),
           "implausible": implausible(c, v["value"], lab)}
    if c.companion_path:
        row["companion"] = {"path": c.companion_path, **res.params[c.companion_path]}
    return row


class _Ledger:
    """What each phase of a round spent: ``book[phase] = [simulations, wall seconds]``, each call
    charging what was spent since the last one to its phase (a round's ``spent`` record)."""

    def __init__(self, out: TraceResult) -> None:
        self.out, self.book = out, {}
        self.t, self.s = time.perf_counter(), out.simulations

    def __call__(self, phase: str) -> None:
        now = time.perf_counter()
        entry = self.book.setdefault(phase, [0, 0.0])
        entry[0] += self.out.simulations - self.s
        entry[1] = round(entry[1] + now - self.t, 2)
        self.t, self.s = now, self.out.simulations


def _joint(fitted: list[Candidate]) -> list[tuple[str, float, float]]:
    return [sp for p in fitted for sp in p.specs()]


def _backward_and_swap(lab: Lab, meas: Measurements, fitted: list[Candidate], runners: dict[str, list[Candidate]],
                       alternatives: dict[str, list[dict[str, Any]]], res: FitResult, bic_now: float, current: Lab,
                       out: TraceResult, ex: Any, names: list[str], n: int, weighting: str,
                       scales: dict[str, float], lab_model: dict[str, np.ndarray], ledger: _Ledger,
                       frozen_ok: bool = True, gains: dict[str, float] | None = None) -> tuple[float, FitResult]:
    """The loop's backward and swap steps after a round accepted ``fitted[-1]`` (module docstring,
    step 4), screened and confirmed as the round's candidates are.

    Backward: an effect accepted earlier that the new one makes redundant is dropped (greedy
    forward choice can take a broad effect first that two narrow ones explain better).  Swap: an
    earlier effect may be the wrong one of a close pair (a bulk modulus where a precharge was),
    which later effects then make up for; each is tried replaced by the runners-up of its own
    round, everything refitted together, and the best swap is taken if it earns
    :data:`BIC_MARGIN`.  Each drop and swap is a screening fit on the steps of the joint fit's
    optimum (``res``; at the fit's tolerance where ``frozen_ok`` is False: a lab whose frozen steps
    did not carry its screening), all refitted together; the best one, where it would be taken, is confirmed
    by a joint fit with its intervals and profiles on the same steps, and taken if that bears it out.  ``fitted``,
    ``runners`` and ``alternatives`` are updated in place; returns the BIC and fit after both steps.
    A drop or swap the joint fit's quadratic cost model says costs more than :data:`PREDICTED_SKIP`
    (:func:`drop_rise`; a swap's less the runner-up's screened BIC gain in its round, ``gains``) is
    not screened; the round's ``predicted`` records each prediction.
    """
    gains = gains or {}
    def frozen(at: FitResult) -> tuple[dict[str, np.ndarray], np.ndarray | None, float]:
        if not frozen_ok:       # screened at the fit's tolerance, from the fit's own outputs
            base = at.model if at.model is not None else simulate_like(at.lab, meas)
            eb = _stack(meas, base, names, scales)
            return base, None, bic(float(eb @ eb), n, len(_joint(fitted)))
        base, steps = simulate_run(at.lab, meas, rtol=SCREEN_RTOL, atol_scale=SCREEN_ATOL_SCALE, record=True)
        out.simulations += 1
        eb = _stack(meas, base, names, scales)
        return base, steps, bic(float(eb @ eb), n, len(_joint(fitted)))

    def screened(jobs: list[tuple]) -> list[tuple[FitResult, float]]:
        done = list(ex.map(_screen_job, jobs))
        out.simulations += sum(r.evaluations for r, _ in done)
        return done

    def confirm(specs: list[tuple[str, float, float]], sres: FitResult) -> tuple[FitResult, float]:
        # on the same steps as the screening fits, judged against the joint optimum on them
        r = _frozen_fit(lab, meas, specs, {path: get_param(sres.lab, path) for path, *_ in specs}, weighting, ex,
                         (base, steps) if frozen_ok else (lab_model, None))
        out.simulations += r.evaluations
        e3 = _stack(meas, r.model, names, scales)
        return r, bic(float(e3 @ e3), n, len(specs))

    if not any(not p.effect.additive for p in fitted[:-1]):
        return bic_now, res         # nothing accepted before this round's effect (offsets are re-judged each round)
    base, steps, b_screen = frozen(res)
    predicted = out.rounds[-1].setdefault("predicted", {})
    while len(fitted) > 1:
        olds = [old for old in fitted[:-1] if not old.effect.additive]     # offsets: re-judged each round
        # a drop the joint fit's curvature says costs more than PREDICTED_SKIP is not screened
        rises = {old.path: drop_rise(res, old.path, get_param(lab, old.path), n) for old in olds}
        predicted.update({f"drop {p}": r for p, r in rises.items() if r is not None})
        olds = [old for old in olds if rises[old.path] is None or rises[old.path] <= PREDICTED_SKIP]
        if not olds:
            break
        jobs = []
        for old in olds:
            specs = _joint([p for p in fitted if p is not old])
            jobs.append((lab, meas, specs, names, n, len(specs), weighting, scales,
                         {path: get_param(res.lab, path) for path, *_ in specs}, base, steps))
        (sres, b3s), old = min(zip(screened(jobs), olds, strict=True), key=lambda x: x[0][1])
        if b3s > b_screen:
            break
        r2, b3 = confirm(_joint([p for p in fitted if p is not old]), sres)
        if b3 > b_screen:
            break
        fitted.remove(old)
        bic_now, res = b3, r2
        out.rounds[-1].setdefault("dropped", []).append(old.path)
        base, steps, b_screen = frozen(res)
    ledger("backward")
    # a swap costs what dropping the old effect does, less what the runner-up gained in their round
    # (screened there without the old one): not screened where that exceeds PREDICTED_SKIP
    rises = {old.path: drop_rise(res, old.path, get_param(lab, old.path), n)
             for old in fitted[:-1] if not old.effect.additive}
    swaps = []
    for old in fitted[:-1]:
        for alt in ([] if old.effect.additive else runners.get(old.path, [])):
            if alt in fitted:
                continue
            rise = rises[old.path]
            if rise is not None and rise - gains.get(alt.path, 0.0) > PREDICTED_SKIP:
                predicted[f"swap {old.path} -> {alt.path}"] = rise - gains.get(alt.path, 0.0)
                continue
            swaps.append((old, alt))
    if not swaps:
        return bic_now, res
    jobs = []
    for old, alt in swaps:
        specs = _joint([alt if p is old else p for p in fitted])
        start = {path: get_param(res.lab, path) for path, *_ in specs if path != alt.path}
        jobs.append((lab, meas, specs, names, n, len(specs), weighting, scales, {**start, alt.path: alt.start(current)},
                     base, steps))
    # a swap to a value pinned at its range's end is no better an answer than an accepted one
    done = [(sw, d) for sw, d in zip(swaps, screened(jobs), strict=True)
            if not d[0].params[sw[1].path]["at_bound"] and not unbounded(d[0].params[sw[1].path]["ci95"])]
    ledger("swap")
    if not done:
        return bic_now, res
    (old, alt), (sres, b4s) = min(done, key=lambda x: x[1][1])
    if not b4s < b_screen - BIC_MARGIN:
        return bic_now, res
    r4, b4 = confirm(_joint([alt if p is old else p for p in fitted]), sres)
    ledger("swap confirm")
    if (b4 < b_screen - BIC_MARGIN and not r4.params[alt.path]["at_bound"]
            and not unbounded(r4.params[alt.path]["ci95"])):
        fitted[fitted.index(old)] = alt
        runners[alt.path] = runners.pop(old.path, [])
        alternatives[alt.path] = alternatives.pop(old.path, [])
        out.rounds[-1].setdefault("swapped", []).append([old.path, alt.path])
        return b4, r4
    return bic_now, res


def _frozen_fit(lab: Lab, meas: Measurements, specs: list[tuple[str, float, float]], start: dict[str, float],
                weighting: str, ex: Any, frozen: tuple[dict[str, np.ndarray], np.ndarray | None],
                intervals: bool = True) -> FitResult:
    """A screening (``intervals`` False) or confirming fit (with its intervals and profiles): on the
    frozen steps ``frozen = (base outputs, steps)`` at :data:`SCREEN_RTOL`, or at the fit's own
    tolerance where the steps are None (a lab whose frozen steps do not carry its trials).  Its BIC
    is comparable with the base's on the same steps only: the integration error at the loose
    tolerance is common to every run on one grid, not to runs on two.  A screening fit stops within
    :data:`SCREEN_BIC_TOL` of its optimum's BIC."""
    base, grid = frozen
    rtol, atol_scale = (SCREEN_RTOL, SCREEN_ATOL_SCALE) if grid is not None else (FIT_RTOL, FIT_ATOL_SCALE)
    return fit(lab, meas, specs, weighting=weighting, start=start, lab_model=base, grid=grid, rtol=rtol,
               atol_scale=atol_scale, intervals=intervals, executor=ex, bic_tol=None if intervals else SCREEN_BIC_TOL)


def _unbiased(meas: Measurements, model: dict[str, np.ndarray], names: list[str]) -> dict[str, dict[str, Any]]:
    """Each signal's residual mean tested against zero (HAC t-test)."""
    return {s: mean_test(meas.signals[s] - model[s]) for s in names}


def _fitted(v: dict[str, Any]) -> str:
    """How a warned-of value was found: a screening fit's (``screened`` rows) is the candidate's alone,
    the effects accepted before it held at their values -- not a joint fit's, and said so."""
    return "fitted alone (the effects accepted before it held)" if v.get("screened") else "fitted"


def _at_bound_warning(c: Candidate, v: dict[str, Any]) -> str:
    unit = f" {param_unit(c.path)}" if param_unit(c.path) else ""
    return (f"{c.effect.name} at {c.path} {_fitted(v)} to {v['value']:.4g}{unit}, the {v['at_bound']} end of the "
            f"range it can plausibly take ({c.effect.lower:g} .. {c.effect.upper:g}{unit}): not accepted -- it stands "
            f"in for more than that effect (a compliance, a volume or a source the model lacks).")


def _implausible_warning(c: Candidate, v: dict[str, Any], lab: Lab) -> str:
    unit = f" {param_unit(c.path)}" if param_unit(c.path) else ""
    lo, hi = c.effect.plausible_range(lab, c.path) or (-math.inf, math.inf)
    return (f"{c.effect.name} at {c.path} {_fitted(v)} to {v['value']:.4g}{unit}: the data point to it, outside the "
            f"{lo:.3g}-{hi:.3g}{unit} physics expects ({c.effect.prior}); not accepted: it stands in for "
            f"something the model lacks.")


#: a backward step's drop, or a swap, is not screened where the joint fit's quadratic cost model
#: (:func:`drop_rise`) says it raises the BIC by more than this: ten times the margin a change
#: needs, so the quadratic model's error (it extrapolates from the optimum) would have to exceed a
#: factor of ten to hide a drop worth taking.  On the outside two-frame recording round 4 screened
#: three drops, 81 simulations, and took none.
PREDICTED_SKIP = 10.0 * BIC_MARGIN


def drop_rise(res: FitResult, path: str, value: float, n: int) -> float | None:
    """The BIC rise dropping ``path`` (back to ``value``, its lab's, the other parameters refitted)
    costs, as the quadratic model of the joint fit ``res``'s cost at its optimum predicts it; ``n``
    the residual's sample count (the BIC's ``N``).

    With ``H = J^T J`` the Gauss-Newton matrix of the stacked residual and ``d`` the parameter's
    move from the optimum (in the fit's coordinate), the least-squares cost with that parameter
    held at the optimum's value plus ``d`` and the others refitted rises by ``d^2 / (H^-1)_jj``
    (the Schur complement; Bates & Watts 1988, s. 6.1), so ``BIC' - BIC = N ln(1 + dRSS / RSS) -
    ln N`` (one parameter fewer).  An effect the lab has at zero (absent: a lag, a leakage, a
    friction weight) is dropped to zero, which a log coordinate cannot reach: its outputs are taken
    as linear in the value itself (they are, for a small lag, leakage or weight), which is a move
    of ``d = 1 / ln 10`` in log10 (the chain rule ``dx/dv = 1 / (v ln 10)`` at the optimum's ``v``).
    None where nothing can be predicted: the parameter was not searched, or the lab has it infinite
    (a rigid wall).
    """
    cv = res.curvature
    if cv is None or path not in cv["paths"]:
        return None
    j = cv["paths"].index(path)
    v0 = float(value)
    if not math.isfinite(v0):
        return None
    if not cv["logs"][j]:
        d = float(cv["x"][j]) - v0
    elif v0 > 0:
        d = float(cv["x"][j]) - math.log10(v0)
    elif v0 == 0:
        d = 1.0 / math.log(10.0)
    else:
        return None
    try:
        inv = np.linalg.inv(cv["jtj"])
    except np.linalg.LinAlgError:
        return None
    if not (inv[j, j] > 0 and cv["rss"] > 0):
        return None
    return n * math.log1p(d * d / float(inv[j, j]) / cv["rss"]) - math.log(n)


def _unbounded_warning(c: Candidate, v: dict[str, Any]) -> str:
    unit = f" {param_unit(c.path)}" if param_unit(c.path) else ""
    lo, hi = v["ci95"]
    return (f"{c.effect.name} at {c.path} {_fitted(v)} to {v['value']:.4g}{unit} with a 95 % interval of {lo:.3g} .. "
            f"{hi:.3g}{unit}: the data cannot tell its size, so it is not accepted.")


def _init_worker() -> None:
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1)


def trace(lab: Lab, meas: Measurements, library: tuple[Effect, ...] = LIBRARY, top: int = 4,
          max_rounds: int = 4, executor: Any = None, weighting: str = "spread", progress: bool = False,
          lab_model: dict[str, np.ndarray] | None = None) -> TraceResult:
    """Find, fit and accept the effects the data carry (module docstring).

    Signatures, screening fits and the confirming fits' differences run on ``executor`` (default: a
    process pool on all cores); ``weighting`` is :func:`nonlinear.calibration.fit.fit`'s (how the
    signals' residuals are scaled).  ``top`` candidates are screened each round: the compliance
    effects (oil modulus, entrained air, each accumulator's precharge and exponent) have signatures
    within a few degrees of each other
    on steady data, so the right one can rank fourth; four screening fits take two waves on two
    cores, as three do.  ``progress`` shows each round's signatures and fits as progress bars on stderr.
    ``lab_model`` is :func:`nonlinear.calibration.fit.simulate_like` of ``lab`` where the caller has
    it (a fit's outputs at its optimum, ``FitResult.model``): the loop then does not simulate the lab again.
    Where the data cannot see the lab's released air (:mod:`nonlinear.calibration.reduce`), the
    rounds run without it and the final joint fit on ``lab`` as it is; ``TraceResult.reduced``
    holds the check and a warning says so.
    """
    import os
    from concurrent.futures import ProcessPoolExecutor

    own = executor is None
    ex = executor or ProcessPoolExecutor(max_workers=os.cpu_count() or 1, initializer=_init_worker)
    try:
        return _trace(lab, meas, library, top, max_rounds, ex, weighting, progress, lab_model)
    finally:
        if own:
            ex.shutdown(cancel_futures=True)


def _trace(lab: Lab, meas: Measurements, library: tuple[Effect, ...], top: int, max_rounds: int,
           ex: Any, weighting: str, progress: bool = False,
           lab_model: dict[str, np.ndarray] | None = None) -> TraceResult:
    from tqdm import tqdm

    names = [n for n in meas.signals if not n.endswith(".command")]
    scales = _scales(meas, weighting)
    out = TraceResult(lab=lab)
    if lab_model is None:
        lab_model = simulate_like(lab, meas)
        out.simulations += 1
    # the rounds run without the released air where the data cannot see it (nonlinear.calibration.reduce):
    # the lab file's own lab and outputs are kept for the answer's final fit
    full_lab, full_model = lab, lab_model
    air = without_released_air(lab, meas, lab_model, names)
    if air is not None:
        air_lab, air_model, out.reduced = air
        out.simulations += 1
        if out.reduced["reduced"]:
            lab, lab_model = air_lab, air_model
    current = lab
    fitted: list[Candidate] = []
    alternatives: dict[str, list[dict[str, Any]]] = {}
    runners: dict[str, list[Candidate]] = {}      # the other candidates fitted in each effect's round
    gains: dict[str, float] = {}        # each runner-up's screened BIC gain in its round
    model = lab_model       # the lab's own outputs: every fit starts from the lab, so none simulates it again
    e = _stack(meas, model, names, scales)
    n = e.size
    k_now = 0
    bic_now = bic(float(e @ e), n, k_now)
    info: dict[str, dict[str, Any]] = {}      # value and interval of each accepted effect
    #: each candidate's signature (columns: its trials' changes of the scaled outputs), taken once
    signatures: dict[str, np.ndarray | None] = {}
    offsets = [c for c in candidates(lab, library, names) if c.effect.additive]
    #: whether this lab's screening runs on frozen steps (False once they failed to carry a trial)
    frozen_ok = [True]
    #: whether the last accepted joint fit ran at the fit's own tolerance (None: none accepted)
    precise: bool | None = None
    #: the last accepted joint fit (its Jacobian starts the final fit's search)
    accepted_fit: FitResult | None = None

    def offset_step() -> None:
        # Sensor offsets need no search: each is its signal's mean misfit, and what it gains is
        # known in closed form (the signal's RSS falls by N_s mean^2), so every offset that earns
        # its place is taken at once, before the physical effects are ranked (and again each round).
        # It is judged on its own signal, with the HAC variance of its mean: the likelihood-ratio
        # statistic is t^2 = (mean / se_HAC)^2, so the BIC change is -t^2 + ln N.  The pooled RSS
        # lost a 5 um offset of a position recorded to 2 um beside the pressures' misfit (all
        # scaled by their spreads), and an i.i.d. variance took a 0.013 bar shift of a coloured
        # ZeMA residual (t = 6.9 i.i.d., 3.6 HAC) for a sensor's offset.
        nonlocal current, model, e, bic_now
        while True:
            gains = []
            for c in offsets:
                if c in fitted:
                    continue
                sig = offset_signal(c.path)
                r = (meas.signals[sig] - model[sig]) / scales[sig]
                test = mean_test(r)
                gains.append((-float(test["t"]) ** 2 + math.log(n), r.size * float(np.mean(r)) ** 2, c, sig,
                              bool(test["biased"])))
            if not gains:
                return
            own, gain, c, sig, biased = min(gains, key=lambda g: g[0])
            if own > -BIC_MARGIN or not biased:
                return
            b = bic(float(e @ e) - gain, n, len(fitted) + 1)       # the pooled BIC the loop tracks
            shift, sd = offset_estimate(meas.signals[sig], model[sig])
            value = get_param(current, c.path) + shift
            ci = [value - 1.96 * sd, value + 1.96 * sd]
            # a round of its own in the record, fitted in closed form (no signature ranking)
            out.rounds.append({"bic_before": bic_now, "ranked": [], "closed_form": True, "accepted": c.path,
                               "fitted": [{"effect": c.effect.name, "path": c.path, "score": None, "bic": b,
                                           "value": value, "ci95": ci}]})
            current = with_params(current, {c.path: value})
            model = {**model, sig: model[sig] + shift}
            e = _stack(meas, model, names, scales)
            bic_now = b
            fitted.append(c)
            info[c.path] = {"value": value, "ci95": ci, "at_bound": ""}

    for _ in range(max_rounds):
        if (all(whiteness(meas.signals[s] - model[s])["white"] for s in names)
                and not any(m["biased"] for m in _unbiased(meas, model, names).values())):
            break
        offset_step()
        # an accepted effect's other readings are the same finding: not sought again as a second effect
        # (on ZeMA cycle 1921 the exponent was taken, then the precharge beside it, the two trading
        # against each other to 1.62 and 149 bar where either alone reads the cycle)
        readings = {alt["path"] for p in fitted for alt in alternatives.get(p.path, [])}
        cands = [c for c in candidates(current, library, names)
                 if c not in fitted and not c.effect.additive and c.path not in readings]
        # one signature per candidate; a periodic source's also a quarter period on (its phase +
        # pi/2), so that it ranks by the residual's projection on both whatever its true phase.
        # Signatures run at SCREEN_RTOL, replayed on the steps of the current lab's run at the
        # same tolerance (the base), so that their differences are the trials' alone.  Each is
        # taken once, in the first round its candidate is ranked: a later round ranks by the
        # projection of its own residual on it -- the sensitivity at the lab as the file has it, a
        # linearisation the fits (nonlinear, from where the search stands) do not rest on
        ledger = _Ledger(out)
        # the round's frozen steps: the current lab at SCREEN_RTOL, recorded; the signatures and
        # every screening fit of the round are replayed on them
        # (a lab screened at the fit's own tolerance runs it only where new signatures need it)
        new = [c for c in cands if c.path not in signatures]
        if frozen_ok[0] or new:
            screen_base, sgrid = simulate_run(current, meas, rtol=SCREEN_RTOL, atol_scale=SCREEN_ATOL_SCALE,
                                              record=True)
            out.simulations += 1
        else:
            screen_base, sgrid = model, None
        es = _stack(meas, screen_base, names, scales)
        k_now = len(_joint(fitted))
        # the BIC the screening fits are judged against: the base's on the frozen steps, or the
        # current model's where the lab is screened at the fit's own tolerance
        bic_screen = bic(float(es @ es), n, k_now) if frozen_ok[0] else bic_now
        if new:
            jobs_sig, owner = [], []
            for i, c in enumerate(new):
                jobs_sig.append((current, meas, {c.path: c.trial(current)}, names, scales, sgrid))
                owner.append(i)
                if c.companion_path:
                    phase = get_param(current, c.companion_path) + math.pi / 2
                    jobs_sig.append((current, meas, {c.path: c.trial(current), c.companion_path: phase}, names,
                                     scales, sgrid))
                    owner.append(i)
            sigs: list[list[np.ndarray | None]] = [[] for _ in new]
            for i, trial in zip(owner, tqdm(ex.map(_signature_job, jobs_sig), total=len(jobs_sig), unit="run",
                                            desc=f"round {len(out.rounds) + 1}: signatures", disable=not progress,
                                            leave=False), strict=True):
                sigs[i].append(trial)
            out.simulations += len(jobs_sig)
            for c, trials in zip(new, sigs, strict=True):
                # the change in the scaled outputs; None where a trial could not be simulated
                signatures[c.path] = (None if any(t is None for t in trials)
                                      else np.column_stack([es - t for t in trials]))
        ledger("signatures")
        scores = []
        starts: dict[str, dict[str, float]] = {}
        for c in cands:
            S = signatures[c.path]
            if S is None:
                continue
            trials = list(S.T)
            if len(trials) == 1:
                s = S[:, 0]
                den = float(np.linalg.norm(s) * np.linalg.norm(e))
                scores.append((abs(float(s @ e)) / den if den > 0 else 0.0, c))
                continue
            coef, *_ = np.linalg.lstsq(S, e, rcond=None)
            ne = float(np.linalg.norm(e))
            scores.append((float(np.linalg.norm(S @ coef)) / ne if ne > 0 else 0.0, c))
            # e ~ (a/a0)(cos t s_0 + sin t s_90): the fit starts at that amplitude and phase
            a0, phase0 = c.trial(current), get_param(current, c.companion_path)
            lo, hi = c.bounds()
            starts[c.path] = {c.path: min(max(a0 * math.hypot(*coef), lo), hi),
                              c.companion_path: math.remainder(phase0 + math.atan2(coef[1], coef[0]), 2 * math.pi)}
        scores.sort(key=lambda x: -x[0])
        tried = []
        rows: list[tuple[Candidate, dict[str, Any]]] = []
        rows_all: list[tuple[Candidate, dict[str, Any]]] = []      # rows keeps only those still in the running
        # each screening fit starts where the search stands: the candidate at its value, or at its
        # trial value where the lab has it absent (zero); a periodic source at its projection's
        # amplitude and phase.  It fits the candidate alone, the accepted effects held at their
        # values (the offsets, linear, projected as always), on the round's frozen steps
        held = [sp for p in fitted if p.effect.additive for sp in p.specs()]
        now = {path: get_param(current, path) for p in fitted for path, *_ in p.specs()}
        chosen, readings, warned = None, [], []
        chosen_screen: dict[str, Any] = {}
        res = None
        for batch in range(1 + MORE_BATCHES):
            more = scores[batch * top:(batch + 1) * top]
            if not more:
                break
            while True:
                grid_s = sgrid if frozen_ok[0] else None
                jobs = [(current, meas, held + c.specs(), names, n, k_now + len(c.specs()), weighting, scales,
                         {c.path: c.start(current), **starts.get(c.path, {})},
                         screen_base if frozen_ok[0] else model, grid_s) for _, c in more]
                done = list(tqdm(ex.map(_screen_job, jobs), total=len(jobs), unit="fit",
                                 desc=f"round {len(out.rounds) + 1}: screening fits", disable=not progress,
                                 leave=False))
                out.simulations += sum(sres.evaluations for sres, _ in done)
                ledger("screening")
                if grid_s is None or not any(sres.fallbacks for sres, _ in done):
                    break
                # a trial the frozen steps did not carry ran adaptively at the loose tolerance: that
                # cost is not smooth, so this lab is screened at the fit's own tolerance from here on
                # (ZeMA's rig: a replay failed on the first trial of a candidate's screening, which
                # then did not move from its start)
                frozen_ok[0] = False
                bic_screen = bic_now
            for (score, c), (sres, b2) in zip(more, done, strict=True):
                tried.append(_row(c, sres, score, b2, lab) | {"screened": True})
                rows.append((c, tried[-1]))
                rows_all.append(rows[-1])
            if batch < MORE_BATCHES and len(scores) > (batch + 1) * top:
                pick, _, _ = choose(rows, bic_screen, lab)
                best = min(t["bic"] for _, t in rows)
                if pick is not None and bic_screen - best > MORE_SHARE * (bic_screen - pick[1]["bic"]):
                    continue        # the next batch first (MORE_SHARE)
            # pinned at its range's end, or an interval that cannot size it: a warning, never the
            # answer; of the readings the data cannot tell apart, the one physics expects is named
            # (:func:`choose`), then confirmed by a joint fit on the round's frozen steps; one the joint
            # fit does not bear out is set aside and the next chosen.  Where every candidate that
            # earned its place was such a warning, the next ranked ones are screened too
            # (:data:`MORE_BATCHES`)
            while True:
                chosen, readings, warned = choose(rows, bic_screen, lab)
                if chosen is None:
                    break
                c, srow = chosen
                specs = _joint(fitted) + c.specs()
                start = {**now, c.path: srow["value"]}
                if c.companion_path:
                    start[c.companion_path] = srow["companion"]["value"]
                # the joint search, its intervals and profiles on the round's frozen steps (smooth
                # and cheap; judged against the base on the same steps), or at the fit's own
                # tolerance where this lab's frozen steps do not carry its trials
                res = _frozen_fit(lab, meas, specs, start, weighting, ex,
                                   (screen_base, sgrid) if frozen_ok[0] else (lab_model, None))
                out.simulations += res.evaluations
                e2 = _stack(meas, res.model, names, scales)
                crow = _row(c, res, srow["score"], bic(float(e2 @ e2), n, len(specs)), lab)
                srow["confirmed"] = crow
                ledger("confirm")
                ok, _, why = choose([(c, crow)], bic_screen, lab)
                if ok is not None:
                    chosen, chosen_screen = (c, crow), srow
                    break
                srow["not_confirmed"] = why[0] if why else (
                    f"the joint fit lowers the BIC by {bic_screen - crow['bic']:.1f}, not by more than {BIC_MARGIN:g}")
                warned += why
                rows = [(a, t) for a, t in rows if a is not c]
            if chosen is not None or not warned:
                break
        # bic_screen: the BIC the round's screening and joint fits were judged against (its base's on
        # the round's frozen steps); a row's "bic" is its screening fit's (the accepted effects held),
        # its "confirmed" the joint fit's
        out.rounds.append({"bic_before": bic_now, "bic_screen": bic_screen,
                           "ranked": [(s, c.path) for s, c in scores[:8]], "fitted": tried, "spent": ledger.book})
        for w in warned:        # once per candidate
            if not any(w.split(" fitted")[0] == old.split(" fitted")[0] for old in out.warnings):
                out.warnings.append(w)
        if chosen is None or res is None:
            break
        c, row = chosen
        out.rounds[-1]["accepted"] = c.path
        if chosen_screen["bic"] > min(t["bic"] for _, t in rows if not t["at_bound"] and not t["unbounded"]
                                      and t["determined"]):
            out.rounds[-1]["named_by_prior"] = c.path     # a reading with a lower BIC lies outside its prior
        alternatives[c.path] = readings
        bic_now = row["bic"]
        fitted.append(c)
        # the runners-up a later swap step may put in its place: those of the round that could be
        # the answer themselves (not pinned, sized, inside their prior) and that, screened, lowered
        # the BIC by at least SWAP_SHARE of what the accepted one did -- a close pair
        gain = bic_screen - chosen_screen["bic"]
        runners[c.path] = [cand for cand, t in rows_all if cand.path != c.path and not t["at_bound"]
                           and not t["unbounded"] and not t["implausible"] and "not_confirmed" not in t
                           and bic_screen - t["bic"] >= SWAP_SHARE * gain]
        gains.update({cand.path: bic_screen - t["bic"] for cand, t in rows_all if cand in runners[c.path]})
        bic_now, res = _backward_and_swap(lab, meas, fitted, runners, alternatives, res, bic_now, current, out, ex,
                                          names, n, weighting, scales, lab_model, ledger, frozen_ok[0], gains)
        accepted_fit = res
        precise = not frozen_ok[0]      # whether the round's joint fits ran at the fit's own tolerance
        current = res.lab
        if res.model is not None:       # the fit's outputs at its optimum: the accepted lab's
            model = res.model
        else:
            model = simulate_like(current, meas)
            out.simulations += 1
        e = _stack(meas, model, names, scales)
        info.update({p: {k: v[k] for k in ("value", "ci95", "at_bound")} for p, v in res.params.items()})
    reduced = out.reduced is not None and out.reduced["reduced"]
    if reduced:     # the answer on the lab as its file says: its released air back
        lab, lab_model = full_lab, full_model
        current = with_params(current, {AIR_PATH: out.reduced["air_release_fraction"]})
    specs = _joint(fitted)
    physical = any(offset_signal(path) is None for path, *_ in specs)
    if precise is False or (reduced and physical):
        # the rounds' joint fits ran on frozen steps at the loose SCREEN_RTOL (their BICs compared on
        # one grid), or without the released air; the answer's values, intervals and profiles come
        # from one joint fit of every accepted effect at the fit's own tolerance on the lab file's
        # model, started from where the last one ended
        before_polish, t_polish = current, time.perf_counter()
        # its first Jacobian the last joint fit's at the same point (``fit``'s ``warm``): where
        # that fit's optimum is this one's to within the stop rule, one simulation in all
        res = fit(lab, meas, specs, weighting=weighting, lab_model=lab_model, executor=ex,
                  start={path: get_param(current, path) for path, *_ in specs},
                  warm=accepted_fit.curvature if accepted_fit is not None else None)
        out.simulations += res.evaluations
        current, model = res.lab, res.model
        e = _stack(meas, model, names, scales)
        bic_now = bic(float(e @ e), n, len(specs))
        info.update({p: {k: v[k] for k in ("value", "ci95", "at_bound")} for p, v in res.params.items()})
        out.polish = {"simulations": res.evaluations, "bic": bic_now,
                      "seconds": round(time.perf_counter() - t_polish, 2),
                      "moved": {p: [get_param(before_polish, p), v["value"]] for p, v in res.params.items()}}
        if reduced:     # the released air's change at the fitted values, both at the fit's tolerance
            again = without_released_air(current, meas, model, names)
            out.simulations += 1
            out.reduced["share_fitted"] = again[2]["share"] if again is not None else {}
    elif reduced:       # offsets alone, or nothing: the lab file's model (with the offsets)
        if specs:
            model = simulate_like(current, meas)
            out.simulations += 1
        else:
            model = full_model
        e = _stack(meas, model, names, scales)
        bic_now = bic(float(e @ e), n, len(specs))
    if reduced:
        air_share = max(out.reduced.get("share_fitted", out.reduced["share"]).values(), default=0.0)
        out.warnings.append(
            f"the loop ranked and screened its candidates on the lab without released air "
            f"(fluid.air_release_fraction {out.reduced['air_release_fraction']:g} set to 0): it changes no fitted "
            f"signal by more than {air_share:.2g} of that signal's noise.  The final joint fit of the accepted "
            f"effects, their values and intervals, ran on the lab as its file says, released air and all.")
        if air_share >= REDUCE_SHARE:
            out.warnings.append(
                f"at the fitted values the released air changes a fitted signal by {air_share:.2g} of its noise, "
                f"more than the {REDUCE_SHARE:g} the loop left it out below: its ranking may differ with it.")
    # and once more at the end, whiteness or not: the whiteness test removes the mean, so a
    # residual that is white may still sit off by a sensor's offset -- left in, it costs the
    # fitted model 15 % of its RMS on the synthetic data, once the physical effect is taken
    offset_step()
    out.accepted = [{"effect": p.effect.name, "description": p.effect.description, "path": p.path,
                     "value": info[p.path]["value"], "ci95": info[p.path]["ci95"], "unit": param_unit(p.path),
                     "at_bound": info[p.path]["at_bound"],
                     "implausible": "" if p.effect.additive else implausible(p, info[p.path]["value"], lab),
                     "bic": bic_now, "alternatives": alternatives.get(p.path, []),
                     **({"companion": {"path": p.companion_path, **info[p.companion_path]}}
                        if p.companion_path else {})}
                    for p in fitted]
    out.lab = current
    out.model = model
    remaining = {s: whiteness(meas.signals[s] - model[s]) for s in names}
    means = _unbiased(meas, model, names)
    if not all(remaining[s]["white"] and not means[s]["biased"] for s in names):
        from nonlinear.calibration.residuals import spectrum_peaks

        rate = {s: float(1.0 / np.median(np.diff(meas.time_of(s)))) for s in names}
        out.unexplained = {s: {"whiteness": remaining[s], "mean": means[s],
                               "peaks": spectrum_peaks(meas.signals[s] - model[s], rate[s])}
                           for s in names if not remaining[s]["white"] or means[s]["biased"]}
    for p in fitted:        # a joint refit of a later round may have pushed an earlier effect to its bound
        if info[p.path]["at_bound"]:
            out.warnings.append(f"{p.effect.name} at {p.path} ended at the {info[p.path]['at_bound']} end of its "
                                f"plausible range in the final joint fit; its value and interval mean little.")
        elif not p.effect.additive and unbounded(info[p.path]["ci95"]):
            lo, hi = info[p.path]["ci95"]
            out.warnings.append(f"{p.effect.name} at {p.path}: its 95 % interval in the final joint fit, {lo:.3g} .. "
                                f"{hi:.3g}, is too wide to size it; the data cannot tell its size.")
    return out
