"""Loadframe position commands: step, sine, ramp, sweep (chirp), or a CSV profile.

Each command gives its position r(t) [m] (vectorised, used by the nonlinear simulator), its mean
absolute velocity (the operating point of the linear valve model) and, for periodic motion, the
harmonics of the supply flow it draws.  A 4-way valve takes oil from the supply line whichever
way the piston moves, so the supply flow is ``A |v(t)|``: a sine of frequency f draws a mean flow
and harmonics at 2f, 4f, ... (the seed's observation in section 2.3: 10 Hz motion, 20 Hz ripple).
For ``v = V cos(wt)``: ``|cos| = 2/pi + sum_k 4 (-1)^(k+1) / (pi (4k^2 - 1)) cos(2k wt)``.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from linhydro.errors import LabError
from linhydro.params import Param, parse_params

__all__ = ["Command", "Hold", "Step", "Sine", "Ramp", "Profile", "Sweep", "command_from_table", "command_row",
           "command_value"]


@dataclass(frozen=True)
class Hold:
    """Hold position 0."""

    def position(self, t: np.ndarray) -> np.ndarray:
        """r(t) [m]."""
        return np.zeros_like(np.asarray(t, dtype=float))

    def mean_abs_velocity(self) -> float:
        """Mean |dr/dt| [m/s]."""
        return 0.0

    def reach(self) -> float:
        """Largest |r| [m]."""
        return 0.0

    def flow_harmonics(self, area: float, count: int = 4) -> list[tuple[float, float]]:
        """(frequency [Hz], amplitude [m^3/s]) of the supply-flow harmonics; none."""
        return []


@dataclass(frozen=True)
class Step:
    """A step of ``amplitude`` at ``time``."""

    amplitude: float
    time: float

    def position(self, t: np.ndarray) -> np.ndarray:
        """r(t) [m]."""
        return np.where(np.asarray(t) >= self.time, self.amplitude, 0.0)

    def mean_abs_velocity(self) -> float:
        """Zero: a step is a transient, not an operating point."""
        return 0.0

    def reach(self) -> float:
        """Largest |r| [m]."""
        return abs(self.amplitude)

    def flow_harmonics(self, area: float, count: int = 4) -> list[tuple[float, float]]:
        """None (not periodic)."""
        return []


@dataclass(frozen=True)
class Sine:
    """``r = offset + amplitude sin(2 pi f (t - start))`` for t >= start."""

    amplitude: float
    frequency: float
    offset: float = 0.0
    start: float = 0.0

    def position(self, t: np.ndarray) -> np.ndarray:
        """r(t) [m]."""
        t = np.asarray(t, dtype=float)
        tt = np.maximum(t - self.start, 0.0)
        return self.offset + self.amplitude * np.sin(2 * math.pi * self.frequency * tt)

    def peak_velocity(self) -> float:
        """omega X [m/s]."""
        return 2 * math.pi * self.frequency * self.amplitude

    def mean_abs_velocity(self) -> float:
        """(2/pi) omega X [m/s]."""
        return 2.0 / math.pi * self.peak_velocity()

    def reach(self) -> float:
        """Largest |r| [m]."""
        return abs(self.offset) + abs(self.amplitude)

    def flow_harmonics(self, area: float, count: int = 4) -> list[tuple[float, float]]:
        """Supply-flow harmonics of ``A |v|``: at 2k f, amplitude 4 A w X / (pi (4k^2 - 1))."""
        q = area * self.peak_velocity()
        return [(2 * k * self.frequency, 4 * q / (math.pi * (4 * k * k - 1))) for k in range(1, count + 1)]


@dataclass(frozen=True)
class Ramp:
    """Constant-rate motion from ``start`` for ``duration``: r = rate (t - start)."""

    rate: float
    start: float
    duration: float

    def position(self, t: np.ndarray) -> np.ndarray:
        """r(t) [m]."""
        tt = np.clip(np.asarray(t, dtype=float) - self.start, 0.0, self.duration)
        return self.rate * tt

    def mean_abs_velocity(self) -> float:
        """|rate| [m/s] (the velocity while ramping)."""
        return abs(self.rate)

    def reach(self) -> float:
        """Largest |r| [m]."""
        return abs(self.rate) * self.duration

    def flow_harmonics(self, area: float, count: int = 4) -> list[tuple[float, float]]:
        """None (not periodic)."""
        return []


@dataclass(frozen=True)
class Profile:
    """A recorded position profile, linearly interpolated (held at the ends)."""

    time: np.ndarray
    values: np.ndarray
    source: str

    def position(self, t: np.ndarray) -> np.ndarray:
        """r(t) [m]."""
        return np.interp(np.asarray(t, dtype=float), self.time, self.values)

    def mean_abs_velocity(self) -> float:
        """Time-average of |dr/dt| over the profile [m/s]."""
        span = self.time[-1] - self.time[0]
        return float(np.sum(np.abs(np.diff(self.values))) / span) if span > 0 else 0.0

    def reach(self) -> float:
        """Largest |r| [m]."""
        return float(np.max(np.abs(self.values)))

    def flow_harmonics(self, area: float, count: int = 4) -> list[tuple[float, float]]:
        """Not computed for a general profile."""
        return []


#: samples per cycle of a sweep's :attr:`Sweep.values` (uniform in phase, so every peak is a sample)
SWEEP_SAMPLES_PER_CYCLE = 100


@dataclass(frozen=True)
class Sweep(Profile):
    """A sine sweep (chirp): ``r = offset + amplitude sin(phi(t - start))`` for ``0 <= t - start <= duration``.

    The phase is that of ``scipy.signal.chirp`` (with ``phi=-90``, which turns its cosine into
    this sine), with f0 = ``start_frequency``, f1 = ``end_frequency``, T = ``duration``:

    * ``law = "linear"``: phi(t) = 2 pi (f0 t + (f1 - f0) t^2 / (2 T)); the frequency rises
      (or falls) by (f1 - f0) / T per second;
    * ``law = "log"``: phi(t) = 2 pi f0 T / ln(f1/f0) (exp(t ln(f1/f0) / T) - 1); the frequency
      rises by the same ratio each second (f0, f1 > 0, f0 != f1).

    Before ``start`` it holds ``offset`` (where the sweep begins, so the command is continuous);
    after the sweep it **holds its last position**, ``offset + amplitude sin(phi(T))``, so the
    command stays continuous (its velocity stops).

    Everything outside the nonlinear kernel treats a sweep as it treats a recorded profile -- it
    *is* one, written in closed form: a precise command (its tracking is judged, by its error, as
    a profile's is in ``nonlinear/check.py``) with no single harmonic, so it adds no supply-flow
    harmonic to a ripple prediction (:meth:`flow_harmonics` is empty, as a profile's) and takes
    no ripple or attenuation target.  ``time``/``values`` are the closed form sampled
    :data:`SWEEP_SAMPLES_PER_CYCLE` times a cycle, uniformly in phase (so the peaks are samples:
    a profile's amplitude, half its range, is the sweep's), for the code that reads a profile's
    samples; the kernel evaluates the closed form (:func:`command_value`).
    """

    time: np.ndarray = field(init=False, repr=False, compare=False)
    values: np.ndarray = field(init=False, repr=False, compare=False)
    source: str = field(init=False, repr=False, compare=False)
    amplitude: float
    start_frequency: float
    end_frequency: float
    duration: float
    offset: float = 0.0
    start: float = 0.0
    law: str = "linear"

    def __post_init__(self) -> None:
        if self.law not in ("linear", "log"):
            raise ValueError(f"law must be 'linear' or 'log', not {self.law!r}")
        f0, f1 = self.start_frequency, self.end_frequency
        if not self.duration > 0 or min(f0, f1) < 0 or f0 == f1 == 0 or (self.law == "log" and (min(f0, f1) <= 0
                                                                                              or f0 == f1)):
            raise ValueError(f"no such sweep: {f0:g} Hz to {f1:g} Hz over {self.duration:g} s ({self.law}); "
                             "command_from_table says why in the lab file's terms")
        total = self.total_phase()
        n = max(int(math.ceil(total / (2 * math.pi) * SWEEP_SAMPLES_PER_CYCLE)), 1)
        phi = np.linspace(0.0, n * 2 * math.pi / SWEEP_SAMPLES_PER_CYCLE, n + 1)
        phi = np.append(phi[phi < total * (1 - 1e-12)], total)
        tau = np.minimum(self._time_at_phase(phi), self.duration)
        tau[-1] = self.duration
        keep = np.concatenate([[True], np.diff(tau) > 0])
        tau, phi = tau[keep], phi[keep]
        object.__setattr__(self, "time", self.start + tau)
        object.__setattr__(self, "values", self.offset + self.amplitude * np.sin(phi))
        word = "logarithmic" if self.law == "log" else "linear"
        object.__setattr__(self, "source", f"{word} sweep {self.start_frequency:g}-{self.end_frequency:g} Hz "
                                           f"over {self.duration:g} s")

    def phase(self, tau: np.ndarray) -> np.ndarray:
        """phi(tau) [rad] at ``tau`` seconds into the sweep (the class docstring's closed form)."""
        tau = np.asarray(tau, dtype=float)
        f0, f1, T = self.start_frequency, self.end_frequency, self.duration
        if self.law == "log":
            b = math.log(f1 / f0)
            return 2 * math.pi * f0 * T / b * np.expm1(tau * b / T)
        return 2 * math.pi * (f0 * tau + (f1 - f0) * tau ** 2 / (2 * T))

    def total_phase(self) -> float:
        """phi(T) [rad], the phase the sweep runs through."""
        return float(self.phase(np.array(self.duration)))

    def _time_at_phase(self, phi: np.ndarray) -> np.ndarray:
        """tau(phi) [s], the inverse of :meth:`phase` (phi increases: the frequency stays >= 0)."""
        f0, f1, T = self.start_frequency, self.end_frequency, self.duration
        c = np.asarray(phi, dtype=float) / (2 * math.pi)
        if self.law == "log":
            b = math.log(f1 / f0)
            return T / b * np.log1p(c * b / (f0 * T))
        k = (f1 - f0) / T
        root = np.sqrt(np.maximum(f0 * f0 + 2 * k * c, 0.0))
        with np.errstate(invalid="ignore", divide="ignore"):
            out = np.where(f0 + root > 0, 2 * c / (f0 + root), 0.0)
        return out

    def frequency_at(self, tau: np.ndarray) -> np.ndarray:
        """Instantaneous frequency [Hz] ``tau`` seconds into the sweep."""
        tau = np.asarray(tau, dtype=float)
        f0, f1, T = self.start_frequency, self.end_frequency, self.duration
        if self.law == "log":
            return f0 * (f1 / f0) ** (tau / T)
        return f0 + (f1 - f0) * tau / T

    def position(self, t: np.ndarray) -> np.ndarray:
        """r(t) [m]: ``offset`` before the start, the sweep, then its last position held."""
        tau = np.clip(np.asarray(t, dtype=float) - self.start, 0.0, self.duration)
        return self.offset + self.amplitude * np.sin(self.phase(tau))

    def peak_velocity(self) -> float:
        """The largest |dr/dt| [m/s]: 2 pi A max(f0, f1) (at the sweep's fast end; an upper bound
        if the phase there is not at a zero crossing)."""
        return 2 * math.pi * abs(self.amplitude) * max(self.start_frequency, self.end_frequency)

    def mean_abs_velocity(self) -> float:
        """Mean |dr/dt| [m/s] over the sweep, exactly: with u = phi(tau),
        (1/T) int |A phi' cos phi| dtau = (A/T) int_0^Phi |cos u| du, and
        int_0^Phi |cos u| du = 2 floor(Phi/pi) + g(Phi mod pi), g(x) = sin x (x <= pi/2), else 2 - sin x.
        For many cycles this is (2/pi) A Phi / T = 4 A f_mean, a sine's (2/pi) omega X."""
        total = self.total_phase()
        whole, rest = divmod(total, math.pi)
        part = math.sin(rest) if rest <= math.pi / 2 else 2.0 - math.sin(rest)
        return abs(self.amplitude) * (2.0 * whole + part) / self.duration

    def reach(self) -> float:
        """Largest |r| [m] (sin over [0, Phi]: its top is 1 once Phi >= pi/2, its bottom -1 once Phi >= 3 pi/2)."""
        total = self.total_phase()
        top = 1.0 if total >= math.pi / 2 else math.sin(total)
        bottom = -1.0 if total >= 1.5 * math.pi else min(0.0, math.sin(total))
        a = abs(self.amplitude)
        return max(abs(self.offset + a * top), abs(self.offset + a * bottom))

    def flow_harmonics(self, area: float, count: int = 4) -> list[tuple[float, float]]:
        """None: a sweep has no single harmonic (its ripple moves with its frequency), as a profile."""
        return []


Command = Hold | Step | Sine | Ramp | Profile | Sweep

_STEP = (Param("amplitude", "m", "length", "Step height", minimum=None),
         Param("time", "s", "time", "Time of the step", default="0 s", inclusive=True))
_SINE = (Param("amplitude", "m", "length", "Sine amplitude"),
         Param("frequency", "Hz", "frequency", "Sine frequency"),
         Param("offset", "m", "length", "Mean position", default="0 m", minimum=None),
         Param("start", "s", "time", "Start time", default="0 s", inclusive=True))
_RAMP = (Param("rate", "m/s", "dimensionless", "Ramp rate", minimum=None),
         Param("start", "s", "time", "Start time", default="0 s", inclusive=True),
         Param("duration", "s", "time", "Ramp duration"))
_SWEEP = (Param("amplitude", "m", "length", "Sweep amplitude"),
          Param("start_frequency", "Hz", "frequency", "Frequency at the start of the sweep", inclusive=True),
          Param("end_frequency", "Hz", "frequency", "Frequency at the end of the sweep", inclusive=True),
          Param("offset", "m", "length", "Mean position", default="0 m", minimum=None),
          Param("start", "s", "time", "Start time", default="0 s", inclusive=True))
_SWEEP_DURATION = Param("duration", "s", "time", "Sweep duration")
_SWEEP_RATE = Param("rate", "Hz/s", "dimensionless", "Sweep rate (linear law)", minimum=None)


def _sweep(table: Mapping[str, object], path: str) -> Sweep:
    """A ``kind = "sweep"`` table: amplitude, start/end frequency, duration or (linear) rate, law."""
    rest = dict(table)
    law = rest.pop("law", "linear")
    if law not in ("linear", "log"):
        raise LabError(f"{path}.law", f"got {law!r}; expected \"linear\" or \"log\" (logarithmic).")
    has_d, has_r = "duration" in rest, "rate" in rest
    duration, rate = rest.pop("duration", None), rest.pop("rate", None)
    vals = parse_params(_SWEEP, rest, path)
    f0, f1 = vals["start_frequency"], vals["end_frequency"]
    if has_d == has_r:
        raise LabError(f"{path}.duration", ("both duration and rate are given" if has_d else "missing") +
                       "; a sweep needs its duration (\"5 s\") or, for a linear sweep, its rate (\"2 Hz/s\").")
    if has_r:
        if law == "log":
            raise LabError(f"{path}.rate", "a logarithmic sweep has no rate in Hz/s; give its duration instead.")
        r = _SWEEP_RATE.parse(rate, path)
        if r == 0.0 or (f1 - f0) * r <= 0.0:
            raise LabError(f"{path}.rate", f"{rate!r} does not go from {f0:g} Hz to {f1:g} Hz; the rate must "
                           "be nonzero with the sign of end_frequency - start_frequency.")
        vals["duration"] = (f1 - f0) / r
    else:
        vals["duration"] = _SWEEP_DURATION.parse(duration, path)
    if law == "log" and (f0 <= 0.0 or f1 <= 0.0 or f0 == f1):
        raise LabError(f"{path}.start_frequency", f"a logarithmic sweep from {f0:g} Hz to {f1:g} Hz is not "
                       "possible; both frequencies must be > 0 Hz and differ (use law = \"linear\", or a sine).")
    if f0 == 0.0 and f1 == 0.0:
        raise LabError(f"{path}.end_frequency", "a sweep from 0 Hz to 0 Hz does not move; give a frequency > 0 Hz.")
    return Sweep(law=law, **vals)


def _profile(table: Mapping[str, object], path: str, base_dir: Path | None) -> Profile:
    from linhydro.units import to_si

    file = table.get("file")
    if not isinstance(file, str):
        raise LabError(f"{path}.file", f"got {file!r}; expected the path of a CSV file.")
    p = Path(file)
    if not p.is_absolute() and base_dir is not None:
        p = base_dir / p
    if not p.is_file():
        raise LabError(f"{path}.file", f"{str(p)!r} does not exist.")
    tcol = table.get("time_column", "time [s]")
    pcol = table.get("position_column", "position [mm]")
    with p.open(newline="") as fh:
        rows = list(csv.DictReader(row for row in fh if not row.startswith("#")))
    if not rows:
        raise LabError(f"{path}.file", f"{str(p)!r} has no data rows.")
    out = []
    for col in (tcol, pcol):
        if col not in rows[0]:
            raise LabError(f"{path}.file", f"{str(p)!r} has no column {col!r}; it has {list(rows[0])}.")
        unit = str(col).split("[")[-1].rstrip("] ") if "[" in str(col) else ""
        si = "s" if col == tcol else "m"
        vals = []
        for i, r in enumerate(rows):
            try:
                vals.append(to_si(f"{float(r[col])} {unit}", si, f"{path}.file row {i + 2} {col}"))
            except ValueError:
                raise LabError(f"{path}.file", f"row {i + 2}, column {col!r}: {r[col]!r} is not a number.") from None
        out.append(np.array(vals))
    t, x = out
    if np.any(np.diff(t) <= 0):
        i = int(np.argmax(np.diff(t) <= 0)) + 3
        raise LabError(f"{path}.file", f"time must increase; row {i} of {str(p)!r} does not.")
    return Profile(t, x, str(p))


def command_from_table(table: object, path: str, base_dir: Path | None = None) -> Command:
    """Build a command from a lab file's ``command`` table (``kind = step|sine|ramp|sweep|csv|hold``)."""
    if table is None:
        return Hold()
    if not isinstance(table, Mapping):
        raise LabError(path, f"got {table!r}; expected a table with kind = \"step\", \"sine\", \"ramp\", "
                       "\"sweep\" or \"csv\".")
    kind = table.get("kind")
    rest = {k: v for k, v in table.items() if k != "kind"}
    if kind == "step":
        return Step(**parse_params(_STEP, rest, path))
    if kind == "sine":
        return Sine(**parse_params(_SINE, rest, path))
    if kind == "ramp":
        return Ramp(**parse_params(_RAMP, rest, path))
    if kind == "sweep":
        return _sweep(rest, path)
    if kind in ("csv", "profile"):          # a recorded profile: "profile" says what, "csv" the format
        return _profile(rest, path, base_dir)
    if kind == "hold":
        return Hold()
    raise LabError(f"{path}.kind", f"got {kind!r}; expected \"step\", \"sine\", \"ramp\", \"sweep\", \"csv\" "
                   "(or \"profile\": a recorded profile) or \"hold\".")


#: the command kinds of the nonlinear kernel's row (:func:`command_row`, :func:`command_value`)
HOLD, STEP, SINE, RAMP, PROFILE, SWEEP = 0.0, 1.0, 2.0, 3.0, 4.0, 5.0


def command_row(cmd: Command, series: Callable[[np.ndarray, np.ndarray], tuple[int, int]]
                ) -> tuple[float, float, float, float, float]:
    """The command as five numbers ``(kind, c1, c2, c3, c4)`` for :func:`command_value`.

    A recorded profile's samples go to the plant's table through ``series(times, values)``, which
    returns where they sit; c1, c2 are then their start and count.  A sweep has six numbers: c1
    amplitude, c2 offset, c3 where its frequency schedule sits in the table -- two samples (start,
    f0), (start + duration, f1) -- and c4 its law (0 linear, 1 log).
    """
    if isinstance(cmd, Sweep):           # before Profile: a sweep is a profile in closed form
        start, _ = series(np.array([cmd.start, cmd.start + cmd.duration]),
                          np.array([cmd.start_frequency, cmd.end_frequency]))
        return SWEEP, cmd.amplitude, cmd.offset, float(start), 1.0 if cmd.law == "log" else 0.0
    if isinstance(cmd, Profile):
        start, count = series(cmd.time, cmd.values)
        return PROFILE, float(start), float(count), 0.0, 0.0
    if isinstance(cmd, Step):
        return STEP, cmd.amplitude, cmd.time, 0.0, 0.0
    if isinstance(cmd, Sine):
        return SINE, cmd.amplitude, cmd.frequency, cmd.offset, cmd.start
    if isinstance(cmd, Ramp):
        return RAMP, cmd.rate, cmd.start, cmd.duration, 0.0
    return HOLD, 0.0, 0.0, 0.0, 0.0


def command_value(kind: float, c1: float, c2: float, c3: float, c4: float, t: float,
                  tab_t: np.ndarray, tab_v: np.ndarray) -> float:
    """Position command r(t) [m] from its row (:func:`command_row`); compiled into the kernel.

    The same shapes as the classes' ``position`` (tests/test_components.py ties them): kind 0
    hold; 1 step (c1 amplitude at time c2); 2 sine (c1 amplitude, c2 frequency, c3 offset, c4
    start); 3 ramp (c1 rate from c2 for c3 seconds); 4 a recorded profile (samples
    ``tab_*[c1 : c1 + c2]``, linearly interpolated, held at the ends); 5 a sweep (c1 amplitude,
    c2 offset, ``tab_t[c3], tab_v[c3]`` its start and start frequency, ``tab_t[c3 + 1],
    tab_v[c3 + 1]`` its end and end frequency, c4 its law: 0 linear, 1 log; :class:`Sweep`).
    """
    if kind == STEP:
        return c1 if t >= c2 else 0.0
    if kind == SINE:
        tt = t - c4
        if tt < 0.0:
            tt = 0.0
        return c3 + c1 * math.sin(2.0 * math.pi * c2 * tt)
    if kind == RAMP:
        tt = t - c2
        if tt < 0.0:
            tt = 0.0
        if tt > c3:
            tt = c3
        return c1 * tt
    if kind == PROFILE:
        i0 = int(c1)
        n = int(c2)
        return np.interp(t, tab_t[i0:i0 + n], tab_v[i0:i0 + n])
    if kind == SWEEP:
        i0 = int(c3)
        t0, f0 = tab_t[i0], tab_v[i0]
        dur, f1 = tab_t[i0 + 1] - t0, tab_v[i0 + 1]
        tt = t - t0
        if tt < 0.0:
            tt = 0.0
        if tt > dur:
            tt = dur
        if c4 == 1.0:
            b = math.log(f1 / f0)
            phi = 2.0 * math.pi * f0 * dur / b * math.expm1(tt * b / dur)
        else:
            phi = 2.0 * math.pi * (f0 * tt + (f1 - f0) * tt * tt / (2.0 * dur))
        return c2 + c1 * math.sin(phi)
    return 0.0
