"""Text and figures of a nonlinear check."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from linhydro.units import dual  # noqa: E402
from nonlinear.model import SimResult  # noqa: E402

__all__ = ["format_check", "plot_traces"]


def _format_reference(rep: dict[str, Any]) -> str:
    """A reference-run check (any scenario but the seed's step-and-sines): every precise frame's measures."""
    L = [f"linhydro check: {rep['lab']} (scenario {rep['scenario']}; each frame against a run with its "
         "disturbers held still)"]
    for w in rep["warnings"]:
        L.append(f"  ! {w}")
    for name, fr in rep["frames"].items():
        judged = " (judged)" if name == rep["disturbed"] else ""
        what = (f"{fr['ripple_frequency'] / 2:g} Hz sine" if fr["kind"] == "sine"
                else fr.get("command", "recorded profile"))
        L.append(f"  {name}{judged}: {what}, disturbed by {', '.join(fr['disturbers'])}")
        L.append(f"    tracking error {fr['tracking_error_min_percent']:+.3f} % / "
                 f"{fr['tracking_error_max_percent']:+.3f} % of the command amplitude (vs. undisturbed)")
        if fr["kind"] == "sine":
            L.append(f"    ripple ({fr['ripple_frequency']:g} Hz) {dual(fr['ripple_amplitude'], 'pressure')}, "
                     f"alone {dual(fr['ripple_amplitude_alone'], 'pressure')}; it tracks "
                     f"{100 * fr['tracking_ratio']:.0f} % of the command undisturbed")
        else:
            L.append(f"    deviation from the command up to {fr['max_abs_deviation_from_command_percent']:.3g} % "
                     "(the loop's own lag, there with or without the others)")
        ex = fr["supply_excursion"]
        L.append(f"    supply at {ex['node']}: min {dual(ex['min'], 'pressure')}, peak {dual(ex['max'], 'pressure')}; "
                 f"{dual(ex['max_deviation_from_undisturbed'], 'pressure')} from the undisturbed at "
                 f"{ex['t_max_deviation']:.3g} s")
        L.append(f"    peak flow {dual(fr['peak_flow'], 'flow', 3)}")
    m = rep["measures"]
    if m.get("peak_pump_flow") is not None:
        L.append(f"  peak pump flow {dual(m['peak_pump_flow'], 'flow', 3)}")
    for k, v in m["orifice_pressure_drop"].items():
        L.append(f"  mean drop across {k}: {dual(v, 'pressure', 3)}")
    s = rep["solver"]
    L.append(f"  solver: {s['method']} rtol {rep['rtol']:g}, {1 + s['reference_runs']} runs of {rep['t_end']:g} s, "
             f"{s['wall_time_s']:.2f} s wall for the first")
    return "\n".join(L + [_verdict(rep)]) + "\n"


def _verdict(rep: dict[str, Any]) -> str:
    t = rep["target"]
    got = (dual(t["measured"], "pressure") if t.get("kind") == "ripple" else f"{t['measured']:.3g} %")
    return f"  {'PASS' if rep['pass'] else 'FAIL'}: target '{t['text']}': {t['loadframe']} measures {got}"


def format_check(rep: dict[str, Any]) -> str:
    """The check report as readable lines, SI with US units beside."""
    if rep.get("method") == "reference run":
        return _format_reference(rep)
    m = rep["measures"]
    L = [f"linhydro check: {rep['lab']} ({rep['scenario']}: {rep['disturber']} steps at {rep['step_time']:g} s, "
         f"{rep['disturbed']} tracks {rep['sine_frequency']:g} Hz)"]
    for w in rep["warnings"]:
        L.append(f"  ! {w}")
    rip = dual(m["ripple_amplitude"], "pressure")
    L.append(f"  ripple at {rep['disturbed']} ({m['ripple_frequency']:g} Hz): {rip}")
    for node, ex in m["excursion"].items():
        st = "does not settle" if ex["settling_time"] is None else f"settles in {ex['settling_time']:.3g} s"
        lo, hi = dual(ex["min"], "pressure"), dual(ex["max"], "pressure")
        L.append(f"  {node:<6} after the step: min {lo}, peak {hi}, {st}")
    L.append(f"  {rep['disturbed']} tracking error: {m['tracking_error_min_percent']:+.2f} % / "
             f"{m['tracking_error_max_percent']:+.2f} % of the command amplitude "
             f"(it tracks {100 * m['tracking']['tracking_ratio']:.0f} % of the command undisturbed)")
    L.append(f"  peak pump flow {dual(m['peak_pump_flow'], 'flow', 3)}; peak loadframe flows: "
             + ", ".join(f"{k} {dual(v, 'flow', 3)}" for k, v in m["peak_flow"].items()))
    for k, v in m["orifice_pressure_drop"].items():
        L.append(f"  steady drop across {k}: {dual(v, 'pressure', 3)}")
    sr = m.get("step_response") or {}
    if sr:
        rt = sr.get("rise_time")
        stt = sr.get("settling_time")
        L.append(f"  {rep['disturber']} step: rise {rt if rt is None else f'{rt:.3g} s'}, "
                 f"settling {stt if stt is None else f'{stt:.3g} s'}")
    s = rep["solver"]
    L.append(f"  solver: {s['method']} rtol {rep['rtol']:g}, {s['nfev']} RHS evaluations, "
             f"{s['wall_time_s']:.2f} s wall for {rep['t_end']:g} s simulated")
    for name, fr in rep.get("frames", {}).items():
        if name != rep["disturbed"]:
            L.append(f"  {name} (also a sine, same run): ripple ({fr['ripple_frequency']:g} Hz) "
                     f"{dual(fr['ripple_amplitude'], 'pressure')}, tracking error "
                     f"{fr['tracking_error_min_percent']:+.2f} % / {fr['tracking_error_max_percent']:+.2f} %")
    L.append(_verdict(rep))
    return "\n".join(L) + "\n"


def plot_traces(sim: SimResult, out: Path, rep: dict[str, Any]) -> None:
    """Pressures at the HPU and each loadframe, flows, and the disturbed loadframe's error."""
    s = sim.signals
    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(9, 8))
    for name in [*rep.get("disturbers", [rep["disturber"]]), rep["disturbed"], "hpu"]:
        key = f"{name}.pressure"
        if key in s:
            axes[0].plot(sim.t, s[key] / 1e6, label=key, lw=0.8)
    axes[0].set_ylabel("pressure [MPa]")
    for key in [*(f"{d}.flow" for d in rep.get("disturbers", [rep["disturber"]])), f"{rep['disturbed']}.flow",
                "hpu.flow"]:
        if key in s:
            axes[1].plot(sim.t, s[key] * 1e3, label=key, lw=0.8)
    axes[1].set_ylabel("flow [L/s]")
    d = rep["disturbed"]
    axes[2].plot(sim.t, s[f"{d}.command"] * 1e3, label=f"{d}.command", lw=0.8)
    axes[2].plot(sim.t, s[f"{d}.position"] * 1e3, label=f"{d}.position", lw=0.8)
    axes[2].set_ylabel("position [mm]")
    axes[2].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    axes[0].set_title(f"{rep['lab']}: nonlinear check")
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
