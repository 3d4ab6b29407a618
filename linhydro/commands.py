"""Loadframe position commands: step, sine, ramp, or a CSV profile.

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
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from linhydro.errors import LabError
from linhydro.params import Param, parse_params

__all__ = ["Command", "Hold", "Step", "Sine", "Ramp", "Profile", "command_from_table", "command_row", "command_value"]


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


Command = Hold | Step | Sine | Ramp | Profile

_STEP = (Param("amplitude", "m", "length", "Step height", minimum=None),
         Param("time", "s", "time", "Time of the step", default="0 s", inclusive=True))
_SINE = (Param("amplitude", "m", "length", "Sine amplitude"),
         Param("frequency", "Hz", "frequency", "Sine frequency"),
         Param("offset", "m", "length", "Mean position", default="0 m", minimum=None),
         Param("start", "s", "time", "Start time", default="0 s", inclusive=True))
_RAMP = (Param("rate", "m/s", "dimensionless", "Ramp rate", minimum=None),
         Param("start", "s", "time", "Start time", default="0 s", inclusive=True),
         Param("duration", "s", "time", "Ramp duration"))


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
    """Build a command from a lab file's ``command`` table (``kind = step|sine|ramp|csv|hold``)."""
    if table is None:
        return Hold()
    if not isinstance(table, Mapping):
        raise LabError(path, f"got {table!r}; expected a table with kind = \"step\", \"sine\", \"ramp\" or \"csv\".")
    kind = table.get("kind")
    rest = {k: v for k, v in table.items() if k != "kind"}
    if kind == "step":
        return Step(**parse_params(_STEP, rest, path))
    if kind == "sine":
        return Sine(**parse_params(_SINE, rest, path))
    if kind == "ramp":
        return Ramp(**parse_params(_RAMP, rest, path))
    if kind in ("csv", "profile"):          # a recorded profile: "profile" says what, "csv" the format
        return _profile(rest, path, base_dir)
    if kind == "hold":
        return Hold()
    raise LabError(f"{path}.kind", f"got {kind!r}; expected \"step\", \"sine\", \"ramp\", \"csv\" "
                   "(or \"profile\": a recorded profile) or \"hold\".")


#: the command kinds of the nonlinear kernel's row (:func:`command_row`, :func:`command_value`)
HOLD, STEP, SINE, RAMP, PROFILE = 0.0, 1.0, 2.0, 3.0, 4.0


def command_row(cmd: Command, series: Callable[[np.ndarray, np.ndarray], tuple[int, int]]
                ) -> tuple[float, float, float, float, float]:
    """The command as five numbers ``(kind, c1, c2, c3, c4)`` for :func:`command_value`.

    A recorded profile's samples go to the plant's table through ``series(times, values)``, which
    returns where they sit; c1, c2 are then their start and count.
    """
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
    ``tab_*[c1 : c1 + c2]``, linearly interpolated, held at the ends).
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
    return 0.0
