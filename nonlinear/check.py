"""``linhydro check``: simulate a lab's scenario and report the crosstalk measures with pass/fail.

The baseline scenario is the lab's own commands: one loadframe steps (the disturber), the others
track sines, as in the seed's section 2.2.2.6.  The judged (disturbed) loadframe is the one a
target names, by default the first sine frame in the file; every sine frame's own ripple and
tracking error are reported from the same run.  Measures (:mod:`nonlinear.measures`):
ripple amplitude at the disturbed loadframe (lock-in at twice its sine frequency, before the
step), pressure minimum/peak at the HPU and at the disturber after the step, settling time back
into a band of 2 % of the set pressure, the disturbed loadframe's tracking error in % of its
command amplitude (seed Fig. 2.28), peak flows and the steady drop across each orifice.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from linhydro.commands import Sine, Step
from linhydro.errors import LabError
from linhydro.filters import find_filters
from linhydro.lab import Lab
from nonlinear.calibration.data import write_signals_csv
from nonlinear.measures import Traces, crosstalk_measures, excursion, rise_time, settling_time
from nonlinear.model import COMPILED_RADAU, SimResult, simulate

__all__ = ["sine_frames", "baseline_roles", "frame_summary", "run_check", "run_step", "write_traces", "valve_warnings"]

#: the seed's single-loadframe step (section 2.2.2.4.4): rise 10-90 % and 2 % settling [s]
SEED_STEP = {"rise_time": 0.11, "settling_time": 0.13}

PRESSURE_BAND = 0.02   # fraction of the set pressure for the pressure settling time


def sine_frames(lab: Lab) -> list[str]:
    """The loadframes that run a sine (a precise command whose tracking the check can judge), in file order."""
    return [lf.name for lf in lab.loadframes if isinstance(lf.command, Sine)]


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
              method: str = COMPILED_RADAU, judged: str | None = None) -> tuple[dict[str, Any], SimResult]:
    """Simulate the baseline scenario of ``lab`` and return (report dict, simulation).

    Parameters
    ----------
    lab : Lab
        The lab; its loadframes' commands are the scenario.
    t_end : float, optional
        Simulated time [s]; default the step time + 5 s.
    rtol : float
        Relative tolerance of the integrator.
    target_error : float
        Pass if the judged loadframe's largest |tracking error| stays under this many %.
    compiled, sample_rate, method
        Passed to :func:`nonlinear.model.simulate` (``method`` is the integrator).
    judged : str, optional
        The loadframe whose measures are ``report["measures"]`` and decide ``report["pass"]``
        (default: the first sine frame in the file; see :func:`baseline_roles`).

    Returns
    -------
    report : dict
        ``"disturbed"``: the judged frame; ``"measures"``: its full measures; ``"frames"``: for every
        loadframe running a sine, :func:`frame_summary` of its own measures (each frame's ripple at
        twice its own sine frequency, its own tracking error) from the same run.
    sim : SimResult
        The simulation.
    """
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
    frames = {name: frame_summary(m if name == sine_lf else measures_at(name)) for name in sine_frames(lab)}
    # pressure on the line side of each loadframe's filter (where the seed's P_LF sits)
    line_side = {}
    for flt in find_filters(lab):
        if flt.tap != lab.loadframe(flt.loadframe).ports[0]:
            line_side[flt.loadframe] = {"node": flt.tap, **excursion(
                tr, f"{flt.tap}.pressure", t_step, t_end, p_set, PRESSURE_BAND * p_set, hold=1.0 / f_sine)}
    m["line_side_excursion"] = line_side
    err = frames[sine_lf]["max_abs_error_percent"]
    report = {
        "lab": lab.name, "scenario": "baseline", "disturber": dist, "disturbed": sine_lf,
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


def valve_warnings(lab: Lab) -> list[str]:
    """Commands the servovalve cannot follow: a sine needing more than the valve's full flow."""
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
