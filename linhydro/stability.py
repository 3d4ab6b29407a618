"""Resonances and stability: network modes, line wave frequencies, loop margins.

* Poles of the lumped network (:meth:`Network.state_space`), split in two kinds: *modes*
  (complex pairs: natural frequency ``|p| / 2 pi``, damping ratio ``-Re(p) / |p|``) and *real
  poles* (corner frequency ``|p| / 2 pi``, time constant ``1 / |p|``; no damping ratio -- a real
  pole does not ring).  Each is put on the part it belongs to by its participation factors
  ``p_k = |w_k v_k| / sum_j |w_j v_j|`` (``v``, ``w`` its right and left eigenvectors; Perez-Arriaga,
  Verghese & Schweppe, IEEE Trans. PAS 101, 1982), summed over each component's states (a line's
  segments, a loadframe's x, v, pA, pB, spool, PID) and each node's pressure; they are independent
  of the states' units.  A loadframe's or the pump's states put a pole in its loop; an unstable
  pole is put in the loop whose gains move it most (its real part's sensitivity to a 1 % rise of
  each loop's gains), since a loop can drive a mode that lives in another part's states.  Stable
  poles are listed up to ``max_frequency``; unstable ones whatever their frequency.
* Lines: quarter-wave ``c / 4L`` (blocked at one end) and half-wave ``c / 2L`` frequencies.
* Loops: each loadframe's position loop ``L = PID(s) G_xu(s)`` (supply pressure held), and the
  pump's pressure loop ``L = PID(s) Z_rest(s)`` where ``Z_rest`` is the impedance the pump sees at
  its outlet (the whole network with the compensator removed).  Gain and phase margins from
  python-control's ``stability_margins``; a warning when a loop is unstable or thin
  (gain margin < 6 dB or phase margin < 30 deg, the usual servo design rule).
* Each loop is judged on its own: a loadframe's closed position loop with the supply held; the
  pump's loop by whether closing it puts a pole in the right half plane (the network's unstable
  poles with the compensator against those without it -- the Nyquist count ``Z - P``) and by
  whether any unstable mode belongs to the pump.  An unstable mode of another part (an actuator's
  hydraulic mode) is that part's, not the pump loop's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import control
import numpy as np

from linhydro.network import Network

__all__ = ["Mode", "RealPole", "LoopMargins", "Poles", "classify_poles", "network_poles", "modes",
           "real_poles", "unstable_modes", "line_resonances", "loadframe_margins", "pump_margins"]

GM_MIN_DB = 6.0
PM_MIN_DEG = 30.0


@dataclass(frozen=True)
class Mode:
    """One complex pole pair of the lumped network (the pole with Im > 0 kept).

    ``part`` is the component or node (``"node X"``) with the largest participation, ``loop`` the
    loop whose states participate most (``"lf1 position loop"``, ``"pump pressure loop"``; None if
    no loop's states take 1 % or more), ``participation`` the shares by part, largest first (those
    >= 1 %).
    """

    frequency: float  # natural frequency |p| / 2 pi [Hz]
    damping: float    # damping ratio -Re(p)/|p| [-]; < 0: unstable
    pole: complex     # [rad/s]
    part: str = ""
    loop: str | None = None
    participation: tuple[tuple[str, float], ...] = ()
    unstable: bool = False   # Re(p) above the marginal tolerance of :func:`classify_poles`

    def as_dict(self) -> dict[str, object]:
        """Plain dict for JSON."""
        return {"frequency_hz": self.frequency, "damping": self.damping, "pole_real": self.pole.real,
                "pole_imag": self.pole.imag, "unstable": self.unstable, "part": self.part, "loop": self.loop,
                "participation": dict(self.participation)}


@dataclass(frozen=True)
class RealPole:
    """One real pole of the lumped network: a decay (or, if positive, a divergence), not a resonance."""

    corner_frequency: float   # |p| / 2 pi [Hz]
    pole: float               # [1/s]
    part: str = ""
    loop: str | None = None
    participation: tuple[tuple[str, float], ...] = ()
    unstable: bool = False    # p above the marginal tolerance of :func:`classify_poles`

    @property
    def time_constant(self) -> float:
        """1 / |p| [s] (inf at the origin)."""
        return math.inf if self.pole == 0 else 1.0 / abs(self.pole)

    def as_dict(self) -> dict[str, object]:
        """Plain dict for JSON."""
        return {"corner_frequency_hz": self.corner_frequency, "pole": self.pole,
                "time_constant_s": self.time_constant if math.isfinite(self.time_constant) else None,
                "unstable": self.unstable, "part": self.part, "loop": self.loop,
                "participation": dict(self.participation)}


@dataclass(frozen=True)
class Poles:
    """The network's poles, split: oscillatory modes and real poles, each sorted by frequency."""

    modes: tuple[Mode, ...]
    real: tuple[RealPole, ...]

    @property
    def unstable(self) -> tuple[Mode | RealPole, ...]:
        """Every unstable mode and real pole, whatever its frequency."""
        return tuple(m for m in self.modes if m.unstable) + tuple(r for r in self.real if r.unstable)


def classify_poles(A: np.ndarray, parts: list[str], loops: dict[str, str] | None = None,
                   f_max: float | None = None, marginal: float = 1e-9) -> Poles:
    """Modes and real poles of ``dx/dt = A x``, each put on the part whose states take part most.

    Parameters
    ----------
    A : (n, n) array
        State matrix.
    parts : list of str, length n
        The part (component or node) each state belongs to.
    loops : dict, optional
        Part -> the loop it closes (a loadframe -> its position loop, the pump -> its pressure loop).
    f_max : float, optional
        Stable poles with ``|p| / 2 pi > f_max`` [Hz] are left out; unstable ones are always kept.
    marginal : float
        A pole with ``Re p <= marginal * max|p|`` counts as stable (a pole at the origin: a sealed
        chamber at null, marginal, not unstable).

    Returns
    -------
    Poles

    Examples
    --------
    >>> wn, z = 2 * math.pi * 50.0, 0.2          # a 50 Hz mode, damping 0.2, and a real pole at -3 1/s
    >>> A = np.array([[0, 1, 0], [-wn**2, -2 * z * wn, 0], [0, 0, -3.0]])
    >>> p = classify_poles(A, ["m", "m", "r"])
    >>> float(round(p.modes[0].frequency, 6)), float(round(p.modes[0].damping, 6)), p.real[0].pole, p.real[0].part
    (50.0, 0.2, -3.0, 'r')
    """
    A = np.asarray(A, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1] or len(parts) != A.shape[0]:
        raise ValueError("require a square A and one part name per state")
    loops = loops or {}
    if A.shape[0] == 0:
        return Poles((), ())
    ev, V = np.linalg.eig(A)
    try:
        W = np.linalg.inv(V)            # rows: left eigenvectors, scaled so that W V = I
    except np.linalg.LinAlgError:
        W = np.linalg.pinv(V)
    scale = float(np.max(np.abs(ev))) or 1.0
    names = list(dict.fromkeys(parts))
    member = np.array([names.index(p) for p in parts])
    modes: list[Mode] = []
    real: list[RealPole] = []
    for i, p in enumerate(ev):
        tol_im = 1e-9 * max(abs(p), 1e-300)
        if p.imag < -tol_im:
            continue                                     # the conjugate of a kept pole
        pf = np.abs(V[:, i] * W[i, :])
        share = np.bincount(member, weights=pf, minlength=len(names))
        share = share / share.sum() if share.sum() > 0 else share
        order = np.argsort(-share)
        part = names[order[0]]
        in_loop = [(share[k], loops[names[k]]) for k in order if names[k] in loops and share[k] >= 0.01]
        loop = in_loop[0][1] if in_loop else None
        top = tuple((names[k], float(share[k])) for k in order if share[k] >= 0.01)
        unstable = p.real > marginal * scale
        f = abs(p) / (2 * math.pi)
        if not unstable and f_max is not None and f > f_max:
            continue
        if abs(p.imag) <= tol_im:
            real.append(RealPole(f, float(p.real), part, loop, top, bool(unstable)))
        else:
            modes.append(Mode(f, -p.real / abs(p), complex(p), part, loop, top, bool(unstable)))
    return Poles(tuple(sorted(modes, key=lambda m: m.frequency)),
                 tuple(sorted(real, key=lambda r: r.corner_frequency)))


def _lumped(net: Network) -> Network:
    return net if net.model == "lumped" else Network(net.lab, "lumped", net.seed_capacitance, net.segments)


def _state_parts(net: Network) -> tuple[list[str], dict[str, str]]:
    """The part each state of ``net.state_space()`` belongs to, and the loop of each part."""
    from linhydro.components import Loadframe, Pump

    parts: list[str] = []
    loops: dict[str, str] = {}
    cap = np.zeros(len(net.nodes))
    for comp, lp in net.parts:
        parts += [comp.name] * lp.A.shape[0]
        keep, idx = net._ports(comp)
        cap[idx] += lp.port_capacitance[keep]
        if isinstance(comp, Loadframe):
            loops[comp.name] = f"{comp.name} position loop"
        elif isinstance(comp, Pump):
            loops[comp.name] = "pump pressure loop"
    parts += [f"node {net.nodes[i]}" for i in np.flatnonzero(cap > 0)]
    return parts, loops


def network_poles(net: Network, f_max: float | None = None, attribute: bool = True) -> Poles:
    """Modes and real poles of the lab's lumped network (see module docstring).

    Parameters
    ----------
    net : Network
        The network (its lumped twin is used for the state space).
    f_max : float, optional
        Stable poles above this [Hz] are left out (default ``analysis.max_frequency``); unstable
        poles are always listed.
    attribute : bool
        Put each unstable pole in the loop whose gains move it most (one more network per loop);
        False leaves the participation's loop.
    """
    f_max = f_max or net.lab.analysis.max_frequency
    lumped = _lumped(net)
    sys = lumped.state_space()
    parts, loops = _state_parts(lumped)
    if len(parts) != sys.nstates:           # pragma: no cover - the state space's own ordering
        raise RuntimeError("state names and parts disagree")
    poles = classify_poles(sys.A, parts, loops, f_max)
    if not poles.unstable or not attribute:
        return poles
    drive = _driving_loops(lumped, [complex(u.pole) for u in poles.unstable])
    fix = {id(u): d for u, d in zip(poles.unstable, drive, strict=True) if d}
    return Poles(tuple(replace(m, loop=fix.get(id(m), m.loop)) for m in poles.modes),
                 tuple(replace(r, loop=fix.get(id(r), r.loop)) for r in poles.real))


def _driving_loops(lumped: Network, unstable: list[complex], rel: float = 0.01) -> list[str | None]:
    """For each unstable pole, the loop whose gains move its real part most.

    Each loop's gains (kp, ki, kd) are raised by ``rel`` in turn; the pole's sensitivity is
    ``d Re(p) / d ln k`` of the nearest pole of the perturbed network.  An unstable pole a loop's
    gain pushes is that loop's, however small the loop's states' participation (a line mode that
    a pump's dead time destabilises lives in the line's states).  None where no loop moves it.
    """
    from linhydro.components import Pump

    lab = lumped.lab
    variants: dict[str, object] = {f"{lf.name} position loop": lab.replace(loadframes=tuple(
        replace(o, kp=o.kp * (1 + rel), ki=o.ki * (1 + rel), kd=o.kd * (1 + rel)) if o.name == lf.name else o
        for o in lab.loadframes)) for lf in lab.loadframes}
    if isinstance(lab.pump, Pump):
        p = lab.pump
        variants["pump pressure loop"] = lab.replace(pump=replace(p, kp=p.kp * (1 + rel), ki=p.ki * (1 + rel),
                                                                   kd=p.kd * (1 + rel)))
    sens: dict[str, np.ndarray] = {}
    for name, v in variants.items():
        ev = np.linalg.eigvals(Network(v, "lumped", lumped.seed_capacitance, lumped.segments).state_space().A)
        sens[name] = np.array([(ev[np.argmin(np.abs(ev - u))].real - u.real) / rel for u in unstable])
    out: list[str | None] = []
    for i, u in enumerate(unstable):
        best = max(sens, key=lambda n: abs(sens[n][i])) if sens else None
        out.append(best if best is not None and abs(sens[best][i]) > 1e-6 * max(abs(u), 1.0) else None)
    return out


def real_poles(net: Network, f_max: float | None = None) -> list[RealPole]:
    """The network's real poles up to ``f_max`` [Hz] (and every unstable one)."""
    return list(network_poles(net, f_max).real)


def unstable_modes(net: Network) -> list[Mode | RealPole]:
    """Every unstable pole of the network, whatever its frequency, with the part and loop it is in."""
    return list(network_poles(net).unstable)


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
    """Oscillatory modes (complex pole pairs) up to ``f_max`` [Hz], and every unstable one above it.

    Real poles are not modes: :func:`real_poles`.
    """
    return list(network_poles(net, f_max).modes)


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


def pump_margins(net: Network, freqs_hz: np.ndarray | None = None) -> LoopMargins:
    """Margins of the pump's pressure loop, from the network impedance the pump sees at ``freqs_hz`` [Hz]."""
    lab = net.lab
    pump = lab.pump
    bare = replace(pump, kp=0.0, ki=0.0, kd=0.0)
    rest = Network(lab.replace(pump=bare), net.model, net.seed_capacitance, net.segments)
    freqs = np.logspace(-2, math.log10(5 * lab.analysis.max_frequency), 3000) if freqs_hz is None else freqs_hz
    node = pump.ports[0]
    z = rest.response(freqs, [f"{node}.flow"], [f"{node}.pressure"])[0, 0]
    # the compensator as the pump applies it: PID, dead time, swashplate lag
    loop_h = z * pump.compensator_response(2j * math.pi * freqs)
    loop = control.frd(loop_h, 2 * math.pi * freqs)
    # the loop's own verdict: does closing it put a pole in the right half plane?  The network's
    # unstable poles with the compensator (Z) against those without it (P): Z - P is the Nyquist
    # encirclement count of this loop.  And no unstable mode may belong to the pump's states.
    closed = network_poles(Network(lab, "lumped", net.seed_capacitance, net.segments))
    open_ = network_poles(Network(lab.replace(pump=bare), "lumped", net.seed_capacitance, net.segments),
                          attribute=False)
    added = _n_unstable(closed) - _n_unstable(open_)
    own = [m for m in closed.unstable if m.loop == "pump pressure loop"]
    return _margins("pump pressure loop", loop, added <= 0 and not own)


def _n_unstable(p: Poles) -> int:
    """Unstable poles counted with their conjugates."""
    return 2 * sum(1 for m in p.modes if m.unstable) + sum(1 for r in p.real if r.unstable)
