"""Measured data in: CSV (units in the header), MATLAB .mat, or a pandas DataFrame.

Columns are named by the lab's points and quantities with a unit in brackets::

    time [s], hpu.pressure [psi], lf2.position [mm], lf2.command [mm], lf1.flow [gpm]

Points are the lab's nodes, loadframes and HPU; quantities are ``pressure``, ``flow``,
``position``, ``command``, ``error``, ``velocity``.  Every value is converted to SI.  Nothing is
resampled or dropped silently: bad data stops with a sentence naming the column or row.

A .mat file holds a vector ``time`` (or ``t``) in seconds and one vector per signal named
``<point>__<quantity>__<unit>`` (``lf2__position__mm``), since MATLAB names cannot hold brackets.
"""

from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from linhydro.errors import LabError
from linhydro.lab import Lab
from linhydro.units import to_si

__all__ = ["Measurements", "read_measurements", "write_signals_csv", "QUANTITY_UNITS"]

#: SI unit of each quantity a column may carry
QUANTITY_UNITS = {"pressure": "Pa", "flow": "m^3/s", "position": "m", "command": "m", "error": "m",
                  "velocity": "m/s"}
#: SI units of the other signals the simulator records (written, not read back)
_OTHER_UNITS = {"pressure_a": "Pa", "pressure_b": "Pa", "dp": "Pa", "spool": "1"}
_HEADER = re.compile(r"^\s*(?P<name>[^\[\]]+?)\s*\[(?P<unit>[^\]]*)\]\s*$")


@dataclass(frozen=True)
class Measurements:
    """Measured signals in SI on one time base.

    Attributes
    ----------
    t : ndarray
        Time [s], strictly increasing: the time base of every signal not in ``times``.
    signals : dict of str to ndarray
        ``"point.quantity"`` to values in SI.
    source : str
        Where they came from.
    times : dict of str to ndarray
        Signals sampled on a time base of their own (a 10 Hz flow beside 100 Hz pressures).
    """

    t: np.ndarray
    signals: dict[str, np.ndarray]
    source: str
    times: dict[str, np.ndarray] = field(default_factory=dict)

    def time_of(self, name: str) -> np.ndarray:
        """The time base [s] of the signal ``name``."""
        return self.times.get(name, self.t)

    @property
    def sample_rate(self) -> float:
        """Median sample rate [Hz]."""
        return float(1.0 / np.median(np.diff(self.t)))


def _points(lab: Lab) -> set[str]:
    return set(lab.nodes()) | {lf.name for lf in lab.loadframes} | {lab.pump.name}


def _check_name(name: str, lab: Lab, where: str) -> str:
    point, _, qty = name.rpartition(".")
    if qty not in QUANTITY_UNITS:
        raise LabError(where, f"{name!r} has no known quantity; expected <point>.<quantity> with quantity one of "
                       f"{', '.join(QUANTITY_UNITS)}.")
    if point not in _points(lab):
        raise LabError(where, f"the lab has no point {point!r}; its points are {', '.join(sorted(_points(lab)))}.")
    if qty in ("position", "command", "error", "velocity") and point not in {lf.name for lf in lab.loadframes}:
        raise LabError(where, f"{name!r}: only a loadframe has a {qty}.")
    return qty


def _assemble(t: np.ndarray, cols: dict[str, tuple[np.ndarray, str]], lab: Lab, source: str,
              min_samples: int) -> Measurements:
    if t.size < min_samples:
        raise LabError(source, f"has {t.size} samples; at least {min_samples} are needed.")
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        raise LabError(f"{source}: time", f"data row {bad[0] + 1} is not a number.")
    dt = np.diff(t)
    nonpos = np.flatnonzero(dt <= 0)
    if nonpos.size:
        raise LabError(f"{source}: time", f"time must increase; it does not at data row {nonpos[0] + 2} "
                       f"({t[nonpos[0]]:g} s then {t[nonpos[0] + 1]:g} s).")
    med = float(np.median(dt))
    gaps = np.flatnonzero(dt > 1.5 * med)
    if gaps.size:
        g = gaps[0]
        raise LabError(f"{source}: time", f"a gap of {dt[g]:g} s after data row {g + 1} (t = {t[g]:g} s), against "
                       f"the usual {med:g} s step; linhydro does not fill gaps -- split the record or resample it.")
    sig: dict[str, np.ndarray] = {}
    for name, (vals, unit) in cols.items():
        qty = _check_name(name, lab, f"{source}: column {name!r}")
        nan = np.flatnonzero(~np.isfinite(vals))
        if nan.size:
            raise LabError(f"{source}: column {name!r}", f"data row {nan[0] + 1} is not a number (NaN or empty).")
        factor = to_si(f"1 {unit}", QUANTITY_UNITS[qty], f"{source}: column {name!r} unit")
        sig[name] = vals * factor
    return Measurements(t, sig, source)


def _from_table(header: list[str], rows: list[list[str]], lab: Lab, source: str, min_samples: int) -> Measurements:
    names: list[tuple[str, str]] = []
    for h in header:
        m = _HEADER.match(h)
        if not m:
            raise LabError(f"{source}: column {h!r}", "needs a unit in brackets, e.g. 'hpu.pressure [psi]'.")
        names.append((m.group("name"), m.group("unit")))
    if names[0][0] not in ("time", "t"):
        raise LabError(f"{source}: column {header[0]!r}", "the first column must be time, e.g. 'time [s]'.")
    data = np.full((len(rows), len(header)), np.nan)
    for i, r in enumerate(rows):
        if len(r) != len(header):
            raise LabError(source, f"data row {i + 1} has {len(r)} values; the header has {len(header)}.")
        for j, v in enumerate(r):
            try:
                data[i, j] = float(v) if v.strip() else math.nan
            except ValueError:
                raise LabError(f"{source}: column {header[j]!r}", f"data row {i + 1}: {v!r} is not a number.") from None
    t = data[:, 0] * to_si(f"1 {names[0][1]}", "s", f"{source}: time unit")
    cols = {n: (data[:, j], u) for j, (n, u) in enumerate(names) if j > 0}
    if len(cols) != len(names) - 1:
        raise LabError(source, "a column name is used twice.")
    return _assemble(t, cols, lab, source, min_samples)


def read_measurements(src: str | Path | Any, lab: Lab, min_samples: int = 20) -> Measurements:
    """Read measured data from a CSV or .mat path, or a pandas DataFrame (see module docstring)."""
    if hasattr(src, "columns") and hasattr(src, "to_numpy"):       # a DataFrame
        header = [str(c) for c in src.columns]
        rows = [[str(v) for v in row] for row in src.to_numpy().tolist()]
        return _from_table(header, rows, lab, "DataFrame", min_samples)
    p = Path(src)
    if not p.is_file():
        raise LabError("--data", f"the data file {str(p)!r} does not exist.")
    if p.suffix.lower() == ".mat":
        from scipy.io import loadmat

        mat = {k: v for k, v in loadmat(p).items() if not k.startswith("__")}
        tkey = "time" if "time" in mat else "t" if "t" in mat else None
        if tkey is None:
            raise LabError(str(p), "has no 'time' (or 't') vector.")
        t = np.asarray(mat.pop(tkey), dtype=float).ravel()
        cols = {}
        for k, v in mat.items():
            parts = k.split("__")
            if len(parts) != 3:
                raise LabError(f"{p}: variable {k!r}",
                               "expected a name <point>__<quantity>__<unit>, e.g. lf2__position__mm.")
            vals = np.asarray(v, dtype=float).ravel()
            if vals.size != t.size:
                raise LabError(f"{p}: variable {k!r}", f"has {vals.size} values; time has {t.size}.")
            cols[f"{parts[0]}.{parts[1]}"] = (vals, parts[2].replace("_per_", "/"))
        return _assemble(t, cols, lab, str(p), min_samples)
    with p.open(newline="", encoding="utf-8") as fh:
        reader = csv.reader(line for line in fh if not line.startswith("#"))
        rows = [r for r in reader if r]
    if not rows:
        raise LabError(str(p), "has no header and no data.")
    return _from_table(rows[0], rows[1:], lab, str(p), min_samples)


def write_signals_csv(t: np.ndarray, signals: dict[str, np.ndarray], path: Path, overwrite: bool = False,
                      comment: str = "") -> None:
    """Write signals as CSV in SI with units in the header (``time [s]``, ``hpu.pressure [Pa]`` ...).

    The form :func:`read_measurements` reads.  An existing file is never replaced unless asked.
    """
    if path.exists() and not overwrite:
        raise LabError("--output", f"{str(path)!r} exists; pass --overwrite to replace it.")
    names = list(signals)
    units = {**QUANTITY_UNITS, **_OTHER_UNITS}
    with path.open("w", newline="") as fh:
        if comment:
            fh.write(f"# {comment}\n")
        w = csv.writer(fh)
        w.writerow(["time [s]"] + [f"{n} [{units.get(n.rpartition('.')[2], '1')}]" for n in names])
        w.writerows(np.column_stack([t] + [signals[n] for n in names]).tolist())
