"""``linhydro check``: simulate a lab's scenario and report the crosstalk measures with pass/fail.

A scenario is every loadframe's command over time: the lab's own commands (``baseline``), or a
named ``[[scenario]]`` of the lab (or of a scenario file) that overrides some frames' commands
(:func:`resolve_scenario`, :func:`apply_scenario`).  Every frame that runs a precise command -- a
sine or a recorded profile -- is measured; its disturbers are the scenario's ``disturbers``, else
the frames that make large flow changes (a step, a ramp, a profile), else every other moving
frame (two sines judge each other; :func:`disturbers_of`).

Two ways to get a frame's undisturbed tracking, chosen per scenario:

* **pre-step** (the seed's section 2.2.2.6): one loadframe steps and every precise frame runs a
  sine that has settled before the step; the undisturbed reference is the same run's window
  before the step (:func:`run_check`'s seed path, unchanged);
* **reference run** (any other scenario): the same scenario run again with the frame's
  disturbers held still; the crosstalk is the difference between the two runs, cycle by cycle
  for a sine (the change of each cycle's amplitude), sample by sample for a profile.  For a
  profile this, not the deviation from the command, is the crosstalk: the deviation from the
  command is mostly the loop's own lag, which no filter on the supply removes and which is there
  with the pump to itself (``tests/labs/profile_lab.toml``: frameA strays 13 % of its amplitude
  from its block cycle, 200 times the 0.066 % that frameB adds).  Each frame also gets its ripple
  at 2f, 4f and 6f of its own sine (a lock-in over whole periods from the settled start: another
  frame's ripple at f' leaks at most ``A' / (pi |2f - f'| L)``, L the window), the supply
  pressure at its node against the undisturbed run, and its peak flow.

The seed path, kept for the seed's labs:  The judged (disturbed) loadframe is the one a
target names, by default the first sine frame in the file; every sine frame's own ripple and
tracking error are reported from the same run.  Measures (:mod:`nonlinear.measures`):
ripple amplitude at the disturbed loadframe (lock-in at twice its sine frequency, before the
step), pressure minimum/peak at the HPU and at the disturber after the step, settling time back
into a band of 2 % of the set pressure, the disturbed loadframe's tracking error in % of its
command amplitude (seed Fig. 2.28), peak flows and the steady drop across each orifice.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from linhydro.commands import Hold, Profile, Ramp, Sine, Step, Sweep
from linhydro.errors import LabError
from linhydro.filters import find_filters
from linhydro.lab import Lab, Scenario, parse_scenarios, read_tables_file
from nonlinear.calibration.data import write_signals_csv
from nonlinear.measures import (
    Traces,
    crosstalk_measures,
    excursion,
    ripple_amplitude,
    rise_time,
    settling_time,
    tracking_error_percent,
)
from nonlinear.model import COMPILED_RADAU, SimResult, simulate

__all__ = ["sine_frames", "precise_frames", "disturbers_of", "resolve_scenario", "apply_scenario", "default_judged",
           "baseline_roles", "frame_summary", "run_check", "run_step", "write_traces", "valve_warnings"]

#: the seed's single-loadframe step (section 2.2.2.4.4): rise 10-90 % and 2 % settling [s]
SEED_STEP = {"rise_time": 0.11, "settling_time": 0.13}

PRESSURE_BAND = 0.02   # fraction of the set pressure for the pressure settling time


def sine_frames(lab: Lab) -> list[str]:
    """The loadframes that run a sine (a precise command whose tracking the check can judge), in file order."""
    return [lf.name for lf in lab.loadframes if isinstance(lf.command, Sine)]


def precise_frames(lab: Lab) -> list[str]:
    """The loadframes that run a precise command (a sine or a recorded profile), in file order."""
    return [lf.name for lf in lab.loadframes if isinstance(lf.command, Sine | Profile)]


def _moving(lab: Lab) -> list[str]:
    return [lf.name for lf in lab.loadframes if not isinstance(lf.command, Hold)]


def disturbers_of(lab: Lab, frame: str, scenario: Scenario | None = None) -> tuple[str, ...]:
    """The loadframes whose motion disturbs ``frame`` in a scenario (``lab`` carries its commands).

    Parameters
    ----------
    lab : Lab
        The lab with the scenario's commands (:func:`apply_scenario`).
    frame : str
        The judged loadframe.
    scenario : Scenario, optional
        Its ``disturbers``, if given, are taken as they are (less ``frame`` itself).

    Returns
    -------
    tuple of str
        The scenario's ``disturbers``; else the frames that make large flow changes -- a step, a
        ramp or a recorded profile; else (or if that leaves only ``frame``) every other frame that
        moves.  ``frame`` is never its own disturber; the tuple is empty when nothing else moves.
    """
    if scenario is not None and scenario.disturbers is not None:
        named = tuple(d for d in scenario.disturbers if d != frame)
        if named:
            return named
    big = [lf.name for lf in lab.loadframes if isinstance(lf.command, Step | Ramp | Profile) and lf.name != frame]
    return tuple(big or [n for n in _moving(lab) if n != frame])


def resolve_scenario(lab: Lab, ref: str | None) -> Scenario | None:
    """The scenario ``ref`` names: None for ``baseline`` (the lab's own commands), a lab's
    ``[[scenario]]`` by name, or the one ``[[scenario]]`` table of a TOML file.

    Raises
    ------
    LabError
        ``ref`` is neither a scenario of the lab nor a readable scenario file (``--scenario``).
    """
    if ref is None or ref == "baseline":
        return None
    for sc in lab.scenarios:
        if sc.name == ref:
            return sc
    p = Path(ref)
    if p.suffix == ".toml" or p.is_file():
        doc = read_tables_file(p, "scenario", "--scenario", "scenario file")
        found = parse_scenarios(doc, lab.loadframes, p.parent, where=str(p))
        if len(found) != 1:
            raise LabError("--scenario", f"{ref!r} holds {len(found)} [[scenario]] tables; a scenario file holds "
                           "exactly one (put several in the lab file and name them).")
        return found[0]
    names = ["baseline", "step", *(sc.name for sc in lab.scenarios)]
    raise LabError("--scenario", f"{ref!r} is not a scenario of {lab.name!r} (it has {', '.join(names)}) nor a "
                   "scenario file (.toml).")


def apply_scenario(lab: Lab, scenario: Scenario | None) -> Lab:
    """``lab`` with the scenario's commands in place of its frames' own (``lab`` itself for None)."""
    if scenario is None:
        return lab
    return lab.replace(loadframes=tuple(replace(lf, command=scenario.commands[lf.name])
                                        if lf.name in scenario.commands else lf for lf in lab.loadframes))


def default_judged(lab: Lab, scenario: Scenario | None = None) -> str:
    """The frame a check judges when no target names one: the first precise frame that is not a
    disturber (or the first precise frame).

    Raises
    ------
    LabError
        No frame runs a precise command.
    """
    precise = precise_frames(lab)
    if not precise:
        raise LabError("loadframe.command", f"no loadframe of {lab.name!r} runs a precise command (a sine, or a "
                       "recorded profile: kind = \"csv\"), so there is no tracking to judge; the check needs "
                       "one, and one that disturbs it (a step command, a sine or a profile).")
    big = {lf.name for lf in lab.loadframes if isinstance(lf.command, Step | Ramp | Profile)}
    named = set(scenario.disturbers or ()) if scenario is not None else set()
    return next((n for n in precise if n not in (named or big)), precise[0])


def _seed_shaped(lab: Lab, scenario: Scenario | None) -> bool:
    """Whether the pre-step method applies: one stepping disturber, every precise frame a sine
    settled (0.5 s + 5 periods) before the step, nothing else moving."""
    steps = [lf for lf in lab.loadframes if isinstance(lf.command, Step)]
    others = [lf for lf in lab.loadframes if isinstance(lf.command, Ramp | Profile)]
    sines = [lf for lf in lab.loadframes if isinstance(lf.command, Sine)]
    if not steps or not sines or others:
        return False
    if scenario is not None and scenario.disturbers not in (None, (steps[0].name,)):
        return False
    return all(steps[0].command.time >= 5.0 / lf.command.frequency + 0.5 for lf in sines)


def baseline_roles(lab: Lab, judged: str | None = None) -> tuple[str, str, float, float]:
    """(disturber, judged loadframe, step time, its sine frequency) of the lab's baseline scenario.

    Parameters
    ----------
    lab : Lab
        The lab; its first loadframe with a step command is the disturber.
    judged : str, optional
        The loadframe whose measures decide pass/fail (a target's frame); it must run a sine.
        Default: the first loadframe in the file that runs a sine.

    Raises
    ------
    LabError
        No step or no sine, ``judged`` unknown or not running a sine, or a step too early for
        some sine frame's undisturbed reference window.
    """
    steps = [lf for lf in lab.loadframes if isinstance(lf.command, Step)]
    sines = [lf for lf in lab.loadframes if isinstance(lf.command, Sine)]
    if not steps or not sines:
        raise LabError("loadframe.command", "the baseline scenario needs one loadframe with a step command "
                       "(the disturber) and one with a sine (the disturbed); this lab has "
                       f"{len(steps)} step(s) and {len(sines)} sine(s).")
    d = steps[0]
    if judged is None:
        s = sines[0]
    else:
        names = [lf.name for lf in lab.loadframes]
        if judged not in names:
            raise LabError("--target", f"the lab has no loadframe {judged!r}; it has {', '.join(names)}.")
        s = lab.loadframe(judged)
        if not isinstance(s.command, Sine):
            raise LabError("--target", f"{judged!r} runs a {type(s.command).__name__.lower()} command; the judged "
                           "loadframe must run a sine (" + ", ".join(x.name for x in sines) + " do).")
    for lf in sines:
        if d.command.time < 5.0 / lf.command.frequency + 0.5:
            raise LabError(f"loadframe.{d.name}.command.time", f"the step at {d.command.time:g} s comes before "
                           f"{lf.name}'s sine has settled (need at least 0.5 s plus 5 sine periods) to measure "
                           "the undisturbed ripple.")
    return d.name, s.name, d.command.time, s.command.frequency


def frame_summary(m: dict[str, Any]) -> dict[str, Any]:
    """The per-frame figures a target reads, from one frame's :func:`~nonlinear.measures.crosstalk_measures`."""
    return {"ripple_amplitude": m["ripple_amplitude"], "ripple_frequency": m["ripple_frequency"],
            "tracking_error_min_percent": m["tracking_error_min_percent"],
            "tracking_error_max_percent": m["tracking_error_max_percent"],
            "max_abs_error_percent": max(abs(m["tracking_error_min_percent"]), abs(m["tracking_error_max_percent"])),
            "tracking_ratio": m["tracking"]["tracking_ratio"]}


def run_check(lab: Lab, t_end: float | None = None, rtol: float = 1e-5, target_error: float = 1.0,
              compiled: bool = True, sample_rate: float = 2000.0,
              method: str = COMPILED_RADAU, judged: str | None = None,
              scenario: Scenario | None = None) -> tuple[dict[str, Any], SimResult]:
    """Simulate one scenario of ``lab`` and return (report dict, simulation).

    Parameters
    ----------
    lab : Lab
        The lab; its loadframes' commands are the default scenario.
    t_end : float, optional
        Simulated time [s]; default the scenario's ``t_end``, else the step time + 5 s (pre-step
        method), else long enough for every command (:func:`_default_t_end`).
    rtol : float
        Relative tolerance of the integrator.
    target_error : float
        Pass if the judged loadframe's largest |tracking error| stays under this many %.
    compiled, sample_rate, method
        Passed to :func:`nonlinear.model.simulate` (``method`` is the integrator).
    judged : str, optional
        The loadframe whose measures are ``report["measures"]`` and decide ``report["pass"]``
        (default: :func:`default_judged`).
    scenario : Scenario, optional
        A named scenario (:func:`resolve_scenario`); None runs the lab's own commands.

    Returns
    -------
    report : dict
        ``"scenario"``, ``"method"`` (``"pre-step"`` or ``"reference run"``, see the module
        docstring), ``"disturbed"``: the judged frame, ``"disturbers"``, ``"measures"``: its full
        measures; ``"frames"``: for every loadframe running a precise command,
        :func:`frame_summary` of its own measures from the same run.
    sim : SimResult
        The simulation (with every command running).
    """
    slab = apply_scenario(lab, scenario)
    if t_end is None and scenario is not None:
        t_end = scenario.t_end
    if _seed_shaped(slab, scenario):
        rep, sim = _run_pre_step(slab, t_end, rtol, target_error, compiled, sample_rate, method, judged)
    else:
        rep, sim = _run_reference(slab, scenario, t_end, rtol, target_error, compiled, sample_rate, method, judged)
    rep["scenario"] = "baseline" if scenario is None else scenario.name
    return rep, sim


def _run_pre_step(lab: Lab, t_end: float | None, rtol: float, target_error: float, compiled: bool,
                  sample_rate: float, method: str, judged: str | None) -> tuple[dict[str, Any], SimResult]:
    """The seed's scenario: one frame steps, the sines' undisturbed tracking is the pre-step window."""
    dist, sine_lf, t_step, f_sine = baseline_roles(lab, judged)
    t_end = t_end if t_end is not None else t_step + 5.0
    if t_end <= t_step + 1.0:
        raise LabError("--t-end", f"{t_end:g} s leaves less than 1 s after the step at {t_step:g} s.")
    sim = simulate(lab, t_end, rtol=rtol, compiled=compiled, sample_rate=sample_rate, method=method)
    tr = Traces(sim.t, sim.signals)
    p_set = lab.pump.set_pressure

    def measures_at(name: str) -> dict[str, Any]:
        return crosstalk_measures(tr, disturbed=name, disturber=dist, hpu=lab.pump.name, step_time=t_step,
                                  sine_frequency=lab.loadframe(name).command.frequency, operating_pressure=p_set,
                                  pressure_band=PRESSURE_BAND * p_set, t_end=t_end)

    m = measures_at(sine_lf)
    frames = {}
    for name in sine_frames(lab):
        mm = m if name == sine_lf else measures_at(name)
        frames[name] = {**frame_summary(mm), "kind": "sine", "disturbers": [dist], "reference": "pre-step window",
                        "supply_excursion": {"node": lab.loadframe(name).ports[0],
                                             **mm["excursion"][name]} if name in mm["excursion"] else None,
                        "peak_flow": mm["peak_flow"].get(name)}
    # pressure on the line side of each loadframe's filter (where the seed's P_LF sits): its
    # excursions after the step, and its ripple in the pre-step window by the same lock-in
    line_side = {}
    r0, r1 = m["reference_window"]
    for flt in find_filters(lab):
        if flt.tap != lab.loadframe(flt.loadframe).ports[0]:
            line_side[flt.loadframe] = {"node": flt.tap, **excursion(
                tr, f"{flt.tap}.pressure", t_step, t_end, p_set, PRESSURE_BAND * p_set, hold=1.0 / f_sine),
                "ripple_amplitude": ripple_amplitude(tr, f"{flt.tap}.pressure", r0, r1, m["ripple_frequency"])}
    m["line_side_excursion"] = line_side
    err = frames[sine_lf]["max_abs_error_percent"]
    report = {
        "lab": lab.name, "scenario": "baseline", "method": "pre-step", "disturber": dist, "disturbers": [dist],
        "disturbed": sine_lf,
        "step_time": t_step, "sine_frequency": f_sine, "t_end": t_end, "rtol": rtol,
        "target": {"text": f"{sine_lf} error < {target_error:g} %", "loadframe": sine_lf, "kind": "error",
                   "max_abs_error_percent": target_error, "measured": err},
        "pass": bool(err < target_error),
        "measures": m, "frames": frames,
        "solver": {"method": sim.method, "nfev": sim.nfev, "njev": sim.njev, "steps": sim.nsteps,
                   "wall_time_s": sim.wall_time,
                   "compiled": sim.compiled, "segments": sim.plant.segments},
        "warnings": valve_warnings(lab) + sim.warnings,
    }
    return report, sim


#: start-up skipped before a frame's measures in the reference-run method [s]: the pump's and the
#: accumulators' start from rest (the same in both runs, so it cancels in the differences, but the
#: absolute pressures and the ripple are read after it)
START_UP = 0.5


def _default_t_end(lab: Lab) -> float:
    """Long enough for every command: a step + 2 s, a ramp's end + 1 s, a profile's end + 0.5 s,
    a sine's settling (0.5 s + 5 periods) + 10 periods; at least 2 s."""
    ends = [2.0]
    for lf in lab.loadframes:
        c = lf.command
        if isinstance(c, Step):
            ends.append(c.time + 2.0)
        elif isinstance(c, Ramp):
            ends.append(c.start + c.duration + 1.0)
        elif isinstance(c, Profile):
            ends.append(float(c.time[-1]) + 0.5)
        elif isinstance(c, Sine):
            ends.append(c.start + max(START_UP, 5.0 / c.frequency) + 10.0 / c.frequency)
    return max(ends)


def _held(lab: Lab, names: tuple[str, ...]) -> Lab:
    return lab.replace(loadframes=tuple(replace(lf, command=Hold()) if lf.name in names else lf
                                        for lf in lab.loadframes))


def _measure_from(lab: Lab, name: str) -> float:
    c = lab.loadframe(name).command
    if isinstance(c, Sine):
        return c.start + max(START_UP, 5.0 / c.frequency)
    return START_UP


def _frame_measures(lab: Lab, name: str, tr: Traces, ref: Traces, disturbers: tuple[str, ...],
                    t_end: float) -> dict[str, Any]:
    """One precise frame's measures in the reference-run method (module docstring)."""
    lf = lab.loadframe(name)
    cmd = lf.command
    node = lf.ports[0]
    p_set = lab.pump.set_pressure
    t0 = _measure_from(lab, name)
    win = tr.t >= t0 - 1e-12
    out: dict[str, Any] = {"kind": "sine" if isinstance(cmd, Sine) else "profile", "disturbers": list(disturbers),
                           "reference": f"run with {', '.join(disturbers)} held still", "measured_from": t0}
    if isinstance(cmd, Sweep):                     # measured as a profile (it is one, in closed form)
        out["command"] = cmd.source
    if isinstance(cmd, Sine):
        f = cmd.frequency
        r1 = t0 + 2.0 / f
        got = tracking_error_percent(tr, name, f, t0, r1, t0, t_end)
        alone = tracking_error_percent(ref, name, f, t0, r1, t0, t_end)
        starts = got["t_mid"] - 0.5 / f
        keep = starts >= t0 - 1e-9
        err = (got["amplitude"][keep] - alone["amplitude"][keep]) / cmd.amplitude * 100.0
        f_rip = 2.0 * f
        n_rip = int(math.floor((t_end - t0) * f_rip * (1.0 + 1e-12)))
        t1 = t0 + n_rip / f_rip
        sig = f"{node}.pressure"
        out.update({
            "tracking_error_min_percent": float(err.min()), "tracking_error_max_percent": float(err.max()),
            "tracking_ratio": float(np.mean(alone["amplitude"][keep])) / cmd.amplitude,
            "ripple_frequency": f_rip,
            "ripple_amplitude": ripple_amplitude(tr, sig, t0, t1, f_rip),
            "ripple_amplitude_alone": ripple_amplitude(ref, sig, t0, t1, f_rip),
            "ripple_harmonics": [(k * f_rip, ripple_amplitude(tr, sig, t0, t0 + math.floor((t_end - t0) * k * f_rip
                                                                                          * (1 + 1e-12))
                                                             / (k * f_rip), k * f_rip)) for k in (1, 2, 3)],
            "cycle_error_percent": err.tolist(), "cycle_t_mid": got["t_mid"][keep].tolist(),
        })
    else:
        e = (tr[f"{name}.position"] - ref[f"{name}.position"])[win]
        a_cmd = 0.5 * float(cmd.values.max() - cmd.values.min())
        if a_cmd <= 0.0:
            raise LabError(f"loadframe.{name}.command", "the recorded profile does not move; there is nothing "
                           "to track.")
        pct = e / a_cmd * 100.0
        lag = (tr[f"{name}.position"] - tr[f"{name}.command"])[win]
        out.update({
            "tracking_error_min_percent": float(pct.min()), "tracking_error_max_percent": float(pct.max()),
            "tracking_ratio": None, "ripple_frequency": None, "ripple_amplitude": None,
            "ripple_amplitude_alone": None, "ripple_harmonics": [],
            "command_amplitude": a_cmd,
            "max_abs_deviation_from_command_percent": float(np.abs(lag).max()) / a_cmd * 100.0,
        })
    out["max_abs_error_percent"] = max(abs(out["tracking_error_min_percent"]), abs(out["tracking_error_max_percent"]))
    p, p_ref = tr[f"{node}.pressure"][win], ref[f"{node}.pressure"][win]
    dev = p - p_ref
    i = int(np.argmax(np.abs(dev)))
    out["supply_excursion"] = {"node": node, "min": float(p.min()), "max": float(p.max()),
                               "drop": p_set - float(p.min()), "min_alone": float(p_ref.min()),
                               "max_deviation_from_undisturbed": float(abs(dev[i])),
                               "t_max_deviation": float(tr.t[win][i])}
    out["peak_flow"] = float(np.abs(tr[f"{name}.flow"][win]).max())
    out["peak_flow_alone"] = float(np.abs(ref[f"{name}.flow"][win]).max())
    return out


def _run_reference(lab: Lab, scenario: Scenario | None, t_end: float | None, rtol: float, target_error: float,
                   compiled: bool, sample_rate: float, method: str,
                   judged: str | None) -> tuple[dict[str, Any], SimResult]:
    """Any scenario: each precise frame against a run with its disturbers held still."""
    judged = judged or default_judged(lab, scenario)
    precise = precise_frames(lab)
    if judged not in precise:
        kind = type(lab.loadframe(judged).command).__name__.lower()
        raise LabError("--target", f"{judged!r} runs a {kind} command in this scenario; the judged loadframe must run "
                       "a precise command, a sine or a recorded profile (" + (", ".join(precise) or "none") + " do).")
    dist = {f: disturbers_of(lab, f, scenario) for f in precise}
    if not dist[judged]:
        raise LabError("loadframe.command", f"nothing in this scenario disturbs {judged!r}: every other loadframe "
                       "holds still; give one a step command, a sine or a profile (or name it in the "
                       "scenario's disturbers).")
    t_end = t_end if t_end is not None else _default_t_end(lab)
    for f in precise:
        c = lab.loadframe(f).command
        t0 = _measure_from(lab, f)
        if isinstance(c, Sine) and (t_end - t0) * c.frequency < 3.0:
            raise LabError("--t-end", f"{t_end:g} s leaves {f}'s {c.frequency:g} Hz sine fewer than 3 whole cycles "
                           f"after it settles at {t0:.3g} s (0.5 s plus 5 periods).")
        if t_end < t0 + 0.5:
            raise LabError("--t-end", f"{t_end:g} s leaves less than 0.5 s of {f}'s command after the start-up "
                           f"({t0:.3g} s).")
    sim = simulate(lab, t_end, rtol=rtol, compiled=compiled, sample_rate=sample_rate, method=method)
    tr = Traces(sim.t, sim.signals)
    refs: dict[tuple[str, ...], Traces] = {}
    for f in precise:
        if dist[f] and dist[f] not in refs:
            r = simulate(_held(lab, dist[f]), t_end, rtol=rtol, compiled=compiled, sample_rate=sample_rate,
                         method=method)
            refs[dist[f]] = Traces(r.t, r.signals)
    frames = {f: _frame_measures(lab, f, tr, refs[dist[f]], dist[f], t_end) for f in precise if dist[f]}
    m = dict(frames[judged])
    p_set = lab.pump.set_pressure
    t0 = m["measured_from"]
    hpu = lab.pump.name
    nodes = list(dict.fromkeys([lab.loadframe(judged).ports[0], *(lab.loadframe(d).ports[0] for d in dist[judged]),
                                lab.pump.ports[0]]))
    m["excursion"] = {n: excursion(tr, f"{n}.pressure", t0, t_end, p_set, PRESSURE_BAND * p_set)
                      for n in nodes if f"{n}.pressure" in tr}
    m["settling_time"] = None                      # no single event to settle from
    m["peak_pressure"] = max(float(np.max(tr[f"{lab.loadframe(d).ports[0]}.pressure"][tr.t >= t0]))
                             for d in dist[judged])
    m["min_pressure"] = min(e["min"] for e in m["excursion"].values())
    m["peak_pump_flow"] = float(np.abs(tr[f"{hpu}.flow"][tr.t >= t0]).max()) if f"{hpu}.flow" in tr else None
    m["peak_flow"] = {lf.name: float(np.abs(tr[f"{lf.name}.flow"][tr.t >= t0]).max()) for lf in lab.loadframes}
    m["orifice_pressure_drop"] = {o.name: float(np.mean(tr[f"{o.name}.dp"][tr.t >= t0])) for o in lab.orifices
                                  if f"{o.name}.dp" in tr}
    m["tracking"] = {"tracking_ratio": m["tracking_ratio"]}
    m["step_response"] = None
    err = frames[judged]["max_abs_error_percent"]
    report = {
        "lab": lab.name, "scenario": "baseline", "method": "reference run", "disturber": dist[judged][0],
        "disturbers": list(dist[judged]), "disturbed": judged, "step_time": None,
        "sine_frequency": getattr(lab.loadframe(judged).command, "frequency", None), "t_end": t_end, "rtol": rtol,
        "target": {"text": f"{judged} error < {target_error:g} %", "loadframe": judged, "kind": "error",
                   "max_abs_error_percent": target_error, "measured": err},
        "pass": bool(err < target_error),
        "measures": m,
        "frames": {f: {k: x for k, x in v.items() if not k.startswith("cycle_")} for f, v in frames.items()},
        "solver": {"method": sim.method, "nfev": sim.nfev, "njev": sim.njev, "steps": sim.nsteps,
                   "wall_time_s": sim.wall_time, "compiled": sim.compiled, "segments": sim.plant.segments,
                   "reference_runs": len(refs)},
        "warnings": valve_warnings(lab) + sim.warnings,
    }
    return report, sim


def valve_warnings(lab: Lab) -> list[str]:
    """Commands the servovalve cannot follow: a sine or a profile needing more than the valve's full flow."""
    out = []
    for lf in lab.loadframes:
        if isinstance(lf.command, Sine):
            need = lf.piston_area * lf.command.peak_velocity()
            have = lf.valve_rated_flow * math.sqrt((lab.pump.set_pressure - lab.tank_pressure)
                                                   / lf.valve_rated_pressure_drop)
            if need > have:
                out.append(f"{lf.name}: the {lf.command.frequency:g} Hz, {lf.command.amplitude * 1e3:g} mm sine "
                           f"needs {need * 15850.32:.3g} gpm peak, more than the valve passes fully open at "
                           f"the set pressure ({have * 15850.32:.3g} gpm); it cannot follow the command.")
        elif isinstance(lf.command, Profile):
            c = lf.command
            need = lf.piston_area * float(np.max(np.abs(np.diff(c.values) / np.diff(c.time)), initial=0.0))
            have = lf.valve_rated_flow * math.sqrt((lab.pump.set_pressure - lab.tank_pressure)
                                                   / lf.valve_rated_pressure_drop)
            if need > have:
                what = f"the {c.source}" if isinstance(c, Sweep) else "the recorded profile"
                out.append(f"{lf.name}: {what} needs {need * 15850.32:.3g} gpm at its fastest, more "
                           f"than the valve passes fully open at the set pressure ({have * 15850.32:.3g} gpm); "
                           "it cannot follow the command.")
    return out


def run_step(lab: Lab, t_end: float | None = None, rtol: float = 1e-5) -> tuple[dict[str, Any], SimResult]:
    """The single-loadframe step scenario: rise and settling of the stepping loadframe."""
    steps = [lf for lf in lab.loadframes if isinstance(lf.command, Step)]
    if not steps:
        raise LabError("loadframe.command", "the step scenario needs a loadframe with a step command.")
    lf = steps[0]
    t0, x1 = lf.command.time, lf.command.amplitude
    t_end = t_end if t_end is not None else t0 + 1.0
    sim = simulate(lab, t_end, rtol=rtol)
    tr = Traces(sim.t, sim.signals)
    sig = f"{lf.name}.position"
    rep = {"lab": lab.name, "scenario": "step", "loadframe": lf.name, "step_time": t0, "amplitude": x1,
           "rise_time": rise_time(tr, sig, t0, x1), "settling_time": settling_time(tr, sig, t0, x1),
           "seed": SEED_STEP, "peak_flow": float(abs(sim.signals[f"{lf.name}.flow"]).max()),
           "solver": {"method": sim.method, "nfev": sim.nfev, "wall_time_s": sim.wall_time},
           "warnings": sim.warnings, "pass": True}
    return rep, sim


def write_traces(sim: SimResult, path: Path, overwrite: bool = False) -> None:
    """Save the time traces as CSV with units in the header (``time [s]``, ``hpu.pressure [Pa]`` ...)."""
    write_signals_csv(sim.t, {n: sim.signals[n] for n in sorted(sim.signals)}, path, overwrite)
