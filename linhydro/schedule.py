"""Time schedules of a component's setting: a relief valve's pressure plateaus, a valve's opening.

A schedule is a piecewise-linear table of ``(time, value)`` points, held constant before the
first point and after the last.  A step is written as two points close together (the switching
time of the real valve): ``[["9.98 s", 0], ["10.03 s", 1]]``.  In a lab file::

    setting = [["0 s", "123 bar"], ["0.05 s", "0 bar"], ["10 s", "0 bar"], ["10.05 s", "118 bar"]]

Values carry the unit of the parameter they schedule (converted to SI on reading); times are in
any time unit.  Both models use the same table: the linear one at ``analysis.time``, the
nonlinear one at every instant (``numpy.interp``, which numba compiles too).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from linhydro.errors import LabError
from linhydro.params import Param
from linhydro.units import to_si

__all__ = ["Schedule", "parse_schedule"]


@dataclass(frozen=True)
class Schedule:
    """A piecewise-linear schedule: times [s] (non-decreasing) and values (SI)."""

    times: tuple[float, ...]
    values: tuple[float, ...]

    def __call__(self, t: float | np.ndarray) -> float | np.ndarray:
        """The value at time(s) t (constant outside the table)."""
        return np.interp(t, self.times, self.values)

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """(times, values) as float arrays, for the kernel."""
        return np.asarray(self.times, dtype=float), np.asarray(self.values, dtype=float)



def parse_schedule(raw: object, decl: Param, path: str) -> Schedule:
    """Read a schedule for the parameter ``decl`` from a lab file's list of [time, value] pairs.

    Raises
    ------
    LabError
        Not a list of pairs, a time that goes back, or a value outside the declaration's bounds.
    """
    field = f"{path}.{decl.name}"
    if not isinstance(raw, Sequence) or isinstance(raw, str) or not raw:
        raise LabError(field, f"got {raw!r}; expected a list of [time, value] pairs, e.g. "
                       f'[["0 s", "100 bar"], ["10 s", "120 bar"]].')
    times, values = [], []
    for i, pair in enumerate(raw):
        if not isinstance(pair, Sequence) or isinstance(pair, str) or len(pair) != 2:
            raise LabError(f"{field}[{i}]", f"got {pair!r}; expected a [time, value] pair.")
        times.append(to_si(pair[0], "s", f"{field}[{i}] time"))
        values.append(decl.parse(pair[1], f"{path}.{decl.name}[{i}]"))
    back = [i for i in range(1, len(times)) if times[i] < times[i - 1]]
    if back:
        i = back[0]
        raise LabError(f"{field}[{i}]", f"time {times[i]:g} s comes after {times[i - 1]:g} s; the times of a "
                       "schedule must not decrease.")
    return Schedule(tuple(times), tuple(values))
