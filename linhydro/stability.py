"""Resonances and stability: network modes, line wave frequencies, loop margins.

* Modes: poles of the lumped network (:meth:`Network.state_space`), as natural frequency
  ``|p| / 2 pi`` and damping ratio ``-Re(p) / |p|``.
* Lines: quarter-wave ``c / 4L`` (blocked at one end) and half-wave ``c / 2L`` frequencies.
* Loops: each loadframe's position loop ``L = PID(s) G_xu(s)`` (supply pressure held), and the
  pump's pressure loop ``L = PID(s) Z_rest(s)`` where ``Z_rest`` is the impedance the pump sees at
  its outlet (the whole network with the compensator removed).  Gain and phase margins from
  python-control's ``stability_margins``; a warning when a loop is unstable or thin
  (gain margin < 6 dB or phase margin < 30 deg, the usual servo design rule).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import control
import numpy as np

from linhydro.network import Network

__all__ = ["Mode", "LoopMargins", "modes", "line_resonances", "loadframe_margins", "pump_margins"]

GM_MIN_DB = 6.0
PM_MIN_DEG = 30.0


@dataclass(frozen=True)
class Mode:
    """One pole pair (or real pole) of the lumped network."""

    frequency: float  # natural frequency [Hz]
    damping: float    # damping ratio [-]
    pole: complex     # [rad/s]


@dataclass(frozen=True)
class LoopMargins:
    """Margins of one feedback loop."""

    loop: str
    gain_margin_db: float          # inf if the phase never crosses -180 deg
    phase_margin_deg: float        # inf if the gain never crosses 1
    gain_crossover_hz: float
    phase_crossover_hz: float
    closed_loop_stable: bool
    warning: str

    def as_dict(self) -> dict[str, object]:
        """Plain dict for JSON (inf as None)."""
        def fin(x: float) -> float | None:
            return None if not math.isfinite(x) else float(x)
        return {"loop": self.loop, "gain_margin_db": fin(self.gain_margin_db),
                "phase_margin_deg": fin(self.phase_margin_deg),
                "gain_crossover_hz": fin(self.gain_crossover_hz),
                "phase_crossover_hz": fin(self.phase_crossover_hz),
                "closed_loop_stable": self.closed_loop_stable, "warning": self.warning}


def modes(net: Network, f_max: float | None = None) -> list[Mode]:
    """Poles of the lumped network up to ``f_max`` [Hz], one entry per conjugate pair."""
    f_max = f_max or net.lab.analysis.max_frequency
    lumped = net if net.model == "lumped" else Network(net.lab, "lumped", net.seed_capacitance, net.segments)
    poles = np.linalg.eigvals(lumped.state_space().A)
    out = []
    for p in poles:
        if p.imag < 0:
            continue
        wn = abs(p)
        f = wn / (2 * math.pi)
        if f > f_max or wn == 0:
            continue
        out.append(Mode(f, -p.real / wn, complex(p)))
    return sorted(out, key=lambda m: m.frequency)


def line_resonances(net: Network) -> list[dict[str, float | str]]:
    """Quarter- and half-wave frequencies of every line [Hz]."""
    fl = net.lab.fluid
    return [{"line": ln.name, "length": ln.length,
             "wave_speed": ln.wave_speed(ln.oil_modulus(net.ctx), fl.density),
             "quarter_wave_hz": ln.quarter_wave_frequency(ln.oil_modulus(net.ctx), fl.density),
             "half_wave_hz": ln.half_wave_frequency(ln.oil_modulus(net.ctx), fl.density)}
            for ln in net.lab.lines]


def _margins(name: str, loop: control.LTI, stable: bool) -> LoopMargins:
    gm, pm, _, wpc, wgc, _ = control.stability_margins(loop)
    gm_db = 20 * math.log10(gm) if gm and math.isfinite(gm) and gm > 0 else math.inf
    pm = float(pm) if pm is not None and math.isfinite(pm) else math.inf
    warn = ""
    if not stable:
        warn = f"{name}: the closed loop is UNSTABLE."
    elif gm_db < GM_MIN_DB or pm < PM_MIN_DEG:
        warn = (f"{name}: thin margins (gain {gm_db:.1f} dB, phase {pm:.0f} deg; want >= "
                f"{GM_MIN_DB:.0f} dB and >= {PM_MIN_DEG:.0f} deg).")
    to_hz = lambda w: float(w) / (2 * math.pi) if w is not None and math.isfinite(w) else math.inf  # noqa: E731
    return LoopMargins(name, gm_db, pm, to_hz(wgc), to_hz(wpc), stable, warn)


def loadframe_margins(net: Network) -> list[LoopMargins]:
    """Position-loop margins of every loadframe (supply pressure held at its operating value)."""
    out = []
    for lf in net.lab.loadframes:
        plant = control.ss(*lf.plant_state_space(net.ctx))
        pid = control.ss(*lf.pid())
        loop = control.series(pid, plant)
        closed = control.feedback(loop, 1)
        ev = closed.poles()
        stable = bool(np.all(ev.real < 1e-9 * np.abs(ev).max()))
        out.append(_margins(f"{lf.name} position loop", loop, stable))
    return out


def pump_margins(net: Network, freqs: np.ndarray | None = None) -> LoopMargins:
    """Margins of the pump's pressure loop, from the network impedance the pump sees."""
    lab = net.lab
    pump = lab.pump
    bare = replace(pump, kp=0.0, ki=0.0, kd=0.0)
    rest = Network(lab.replace(pump=bare), net.model, net.seed_capacitance, net.segments)
    freqs = np.logspace(-2, math.log10(5 * lab.analysis.max_frequency), 3000) if freqs is None else freqs
    node = pump.ports[0]
    z = rest.response(freqs, [f"{node}.flow"], [f"{node}.pressure"])[0, 0]
    # the compensator as the pump applies it: PID, dead time, swashplate lag
    loop_h = z * pump.compensator_response(2j * math.pi * freqs)
    loop = control.frd(loop_h, 2 * math.pi * freqs)
    # closed-loop stability from the lumped state space of the whole network (pump included)
    lumped = Network(lab, "lumped", net.seed_capacitance, net.segments)
    ev = np.linalg.eigvals(lumped.state_space().A)
    # a pole at the origin (a loadframe at null: sealed chambers) is marginal, not unstable
    stable = bool(np.all(ev.real < 1e-9 * np.abs(ev).max()))
    return _margins("pump pressure loop", loop, stable)
