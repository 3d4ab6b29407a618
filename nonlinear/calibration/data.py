"""Measured data in: CSV (units in the header), MATLAB .mat, or a pandas DataFrame.

Columns are named by the lab's points and quantities with a unit in brackets::

    time [s], hpu.pressure [psi], lf2.position [mm], lf2.command [mm], lf1.flow [gpm]

Points are the lab's nodes, loadframes and HPU; quantities are ``pressure``, ``flow``,
``position``, ``command``, ``error``, ``velocity``.  Every value is converted to SI.  Nothing is
resampled or dropped silently: bad data stops with a sentence naming the column or row.

A .mat file holds a vector ``time`` (or ``t``) in seconds and one vector per signal named
``<point>__<quantity>__<unit>`` (``lf2__position__mm``), since MATLAB names cannot hold brackets.

Besides the points, ``<component>.flow`` names the flow through any two-port component of the lab
(a line or an orifice: the simulator records ``<orifice>.flow``).

Data as they come: a data description (.toml)
---------------------------------------------
Rig files name their columns their own way (``PS1_bar_c1789_acc130``), hold several cycles side
by side, or one record per row.  A TOML *data description* maps them to the lab's signal names
without editing the data; :func:`read_measurements` reads it when the path ends in ``.toml``::

    [data]
    description = "ZeMA cycle 1789, accumulators at 130 bar"   # optional
    start = "0 s"      # optional crop window on every source's time (default: all samples);
    stop = "60 s"      #   a crop is stated in Measurements.source

    [[data.source]]
    file = "zema_acc_precharge_100Hz.csv"     # relative to this .toml file's folder (or absolute)
    comment = "#"                              # default "#": from it to the line's end is ignored; "" for none
    layout = "columns"                         # default: a time column, one column per signal
    time = { column = "t_s", unit = "s" }
    [data.source.signals]
    "hpu.pressure" = { column = "PS1_bar_c1789_acc130", unit = "bar" }

    [[data.source]]
    file = "zema_flow_valve_x_leak_10Hz.csv"
    layout = "rows"            # one record per row: label columns, then samples across columns
    samples = "v"              # the sample columns are v0, v1, v2 ... (every index from 0, none missing)
    rate = "10 Hz"             # t_k = start_time + k / rate
    start_time = "0 s"         # optional, default "0 s"
    [data.source.signals]
    "lf1.flow" = { select = { cycle = 1790, sensor = "FS1" }, unit = "l/min" }   # the one row whose labels match

Every signal needs its unit (none is assumed); values become SI.  ``select`` compares numbers as
numbers and strings as text, and must match exactly one row.  Each source keeps its own time
base, nothing is resampled: signals of a source whose time base equals the first source's (the
same number of samples, times equal to within 1e-9 of a step) are on ``Measurements.t``; the
others also have their time base in ``Measurements.times`` (see :meth:`Measurements.time_of`).
A signal named twice, an unknown key, a missing column (close matches are listed), a ``select``
matching no or several rows, a unit of the wrong dimension, NaN, time not increasing, a gap, or
a name the lab does not have each stop with a sentence naming the file, the key and the value.
"""

from __future__ import annotations

import csv
import difflib
import math
import re
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from linhydro.components import Loadframe
from linhydro.errors import LabError
from linhydro.lab import Lab
from linhydro.transducer import QUANTITY_UNITS as _QUANTITY_UNITS
from linhydro.units import to_si

__all__ = ["Measurements", "read_measurements", "write_signals_csv", "QUANTITY_UNITS"]

#: SI unit of each quantity a column may carry
QUANTITY_UNITS = _QUANTITY_UNITS      # one table: the transducers' (linhydro/transducer.py)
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
    units : dict of str to str
        The unit each signal was recorded in (``"bar"``), as the file gave it; the values are SI
        whatever it says.  Reports give findings in these units.  Empty: SI.
    """

    t: np.ndarray
    signals: dict[str, np.ndarray]
    source: str
    times: dict[str, np.ndarray] = field(default_factory=dict)
    units: dict[str, str] = field(default_factory=dict)

    def time_of(self, name: str) -> np.ndarray:
        """The time base [s] of the signal ``name``."""
        return self.times.get(name, self.t)

    @property
    def sample_rate(self) -> float:
        """Median sample rate [Hz]."""
        return float(1.0 / np.median(np.diff(self.t)))


def _points(lab: Lab) -> set[str]:
    return set(lab.nodes()) | {lf.name for lf in lab.loadframes} | {lab.pump.name}


def _two_ports(lab: Lab) -> set[str]:
    """Components with two ports (lines, orifices): ``<name>.flow`` is the flow through them."""
    return {c.name for c in lab.components() if len(c.ports) == 2 and not isinstance(c, Loadframe)}


def _check_name(name: str, lab: Lab, where: str) -> str:
    point, _, qty = name.rpartition(".")
    if qty not in QUANTITY_UNITS:
        raise LabError(where, f"{name!r} has no known quantity; expected <point>.<quantity> with quantity one of "
                       f"{', '.join(QUANTITY_UNITS)}.")
    points, branches = _points(lab), _two_ports(lab)
    if point in branches and point not in points:
        if qty != "flow":
            raise LabError(where, f"{name!r}: {point!r} is a two-port component; only its flow ({point}.flow) "
                           f"is a signal.")
        return qty
    if point not in points:
        raise LabError(where, f"the lab has no point {point!r}; its points are {', '.join(sorted(points))}"
                       + (f", and <name>.flow may name the flow through {', '.join(sorted(branches))}."
                          if branches else "."))
    if qty == "flow" and point in branches:
        raise LabError(where, f"{name!r} is ambiguous: {point!r} is both a point and a two-port component; "
                       f"rename one in the lab file.")
    if qty in ("position", "command", "error", "velocity") and point not in {lf.name for lf in lab.loadframes}:
        raise LabError(where, f"{name!r}: only a loadframe has a {qty}.")
    return qty


def _data_row(i: int) -> str:
    return f"data row {i + 1}"


def _check_time_finite(t: np.ndarray, where: str, row: Callable[[int], str] = _data_row) -> None:
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        v = t[int(bad[0])]
        what = "empty or NaN" if np.isnan(v) else f"{v:g}"
        raise LabError(where, f"{row(int(bad[0]))} is {what}; expected a finite time.")


def _check_time(t: np.ndarray, where: str, min_samples: int, row: Callable[[int], str] = _data_row) -> None:
    """Enough samples, finite, strictly increasing, no gaps; ``row(i)`` names sample ``i`` for people."""
    if t.size < min_samples:
        raise LabError(where, f"has {t.size} samples; at least {min_samples} are needed.")
    _check_time_finite(t, where, row)
    dt = np.diff(t)
    nonpos = np.flatnonzero(dt <= 0)
    if nonpos.size:
        k = int(nonpos[0])
        raise LabError(where, f"time must increase; it does not at {row(k + 1)} ({t[k]:g} s then {t[k + 1]:g} s).")
    med = float(np.median(dt))
    gaps = np.flatnonzero(dt > 1.5 * med)
    if gaps.size:
        g = int(gaps[0])
        raise LabError(where, f"a gap of {dt[g]:g} s after {row(g)} (t = {t[g]:g} s), against "
                       f"the usual {med:g} s step; linhydro does not fill gaps -- split the record or resample it.")


def _convert(name: str, vals: np.ndarray, unit: str, lab: Lab, where: str,
             row: Callable[[int], str] = _data_row) -> np.ndarray:
    """A signal's values in SI, after checking its name against the lab, NaN and its unit's dimension."""
    qty = _check_name(name, lab, where)
    nan = np.flatnonzero(~np.isfinite(vals))
    if nan.size:
        v = vals[int(nan[0])]
        what = "empty or NaN" if np.isnan(v) else f"{v:g}"
        raise LabError(where, f"{row(int(nan[0]))} is {what}; expected a finite number.")
    try:
        return vals * to_si(f"1 {unit}", QUANTITY_UNITS[qty], f"{where} unit")
    except LabError as exc:
        raise LabError(exc.field, f"the unit {unit!r} does not fit a {qty}: {exc.message}") from None


def _assemble(t: np.ndarray, cols: dict[str, tuple[np.ndarray, str]], lab: Lab, source: str,
              min_samples: int, where: Mapping[str, str] | None = None, time_where: str = "time",
              row: Callable[[int], str] = _data_row) -> Measurements:
    """Measurements from columns; ``where`` names each signal's origin for errors (default: its column)."""
    where = where or {}
    _check_time(t, f"{source}: {time_where}", min_samples, row)
    sig = {name: _convert(name, vals, unit, lab, f"{source}: {where.get(name, f'column {name!r}')}", row)
           for name, (vals, unit) in cols.items()}
    return Measurements(t, sig, source, units={name: unit for name, (_, unit) in cols.items()})


def _from_table(header: list[str], rows: list[list[str]], lab: Lab, source: str, min_samples: int) -> Measurements:
    names: list[tuple[str, str]] = []
    if header:
        header = [header[0].lstrip("\ufeff"), *header[1:]]      # a spreadsheet's byte-order mark
    if len(header) == 1 and ";" in header[0]:
        raise LabError(f"{source}: header", f"{header[0]!r} is one column: linhydro reads comma-separated "
                       "values; save the file with commas (a semicolon-separated export will not do).")
    for h in header:
        m = _HEADER.match(h)
        if not m:
            raise LabError(f"{source}: column {h!r}", "needs a unit in brackets, e.g. 'hpu.pressure [psi]'.")
        names.append((m.group("name"), m.group("unit")))
    seen: set[str] = set()
    for n, _ in names:
        if n in seen:
            raise LabError(f"{source}: column {n!r}", "the signal has two columns; keep one.")
        seen.add(n)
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
    return _assemble(t, cols, lab, source, min_samples)


# ---- data descriptions (.toml) -----------------------------------------------------------------

_DATA_KEYS = ("description", "start", "stop", "source")
_SOURCE_KEYS = {"columns": ("file", "comment", "layout", "time", "signals"),
                "rows": ("file", "comment", "layout", "samples", "rate", "start_time", "signals")}
_SIGNAL_KEYS = {"columns": ("column", "unit"), "rows": ("select", "unit")}


def _close(word: str, options: list[str] | tuple[str, ...]) -> str:
    near = difflib.get_close_matches(word, list(options), n=3, cutoff=0.6)
    return f" (did you mean {' or '.join(repr(n) for n in near)}?)" if near else ""


def _keys(table: dict[str, Any], allowed: tuple[str, ...], where: str, what: str) -> None:
    for k in table:
        if k not in allowed:
            raise LabError(where, f"unknown key {k!r} in {what}{_close(k, allowed)}; the keys are "
                           f"{', '.join(allowed)}.")


def _table(value: Any, where: str, example: str) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise LabError(where, f"got {value!r}; expected a table such as {example}.")
    return value


def _text(table: dict[str, Any], key: str, where: str, example: str, default: str | None = None) -> str:
    if key not in table:
        if default is not None:
            return default
        raise LabError(where, f"the key {key!r} is missing; give it, e.g. {key} = {example}.")
    v = table[key]
    if not isinstance(v, str):
        raise LabError(f"{where}.{key}", f"got {v!r}; expected text such as {example}.")
    return v


def _read_text_table(path: Path, fname: str, comment: str, where: str
                     ) -> tuple[list[str], list[list[str]], list[int]]:
    """Header, data rows and each data row's line number in the file (comments and blank lines skipped)."""
    if not path.is_file():
        raise LabError(f"{where}.file", f"the data file {str(path)!r} does not exist.")
    rows: list[list[str]] = []
    lines: list[int] = []
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            for n, line in enumerate(fh, start=1):
                if comment:
                    line = line.split(comment, 1)[0]
                if not line.strip():
                    continue
                rows.append([c.strip() for c in next(csv.reader([line]))])
                lines.append(n)
    except (OSError, UnicodeDecodeError) as exc:
        raise LabError(f"{where}.file", f"cannot read {str(path)!r} as UTF-8 text ({exc}).") from None
    if not rows:
        raise LabError(f"{where}.file", f"{fname!r} has no header and no data.")
    header = rows[0]
    for r, n in zip(rows[1:], lines[1:], strict=True):
        if len(r) != len(header):
            raise LabError(f"{where}.file", f"{fname!r}, line {n}: {len(r)} values, but the header "
                           f"(line {lines[0]}) has {len(header)} columns.")
    return header, rows[1:], lines[1:]


def _column_index(header: list[str], col: str, fname: str, where: str) -> int:
    if header.count(col) > 1:
        raise LabError(where, f"{fname!r} has {header.count(col)} columns named {col!r}; which one is meant is "
                       f"not clear -- rename them in the file.")
    if col in header:
        return header.index(col)
    near = difflib.get_close_matches(col, header, n=5, cutoff=0.5)
    hint = (f"close matches: {', '.join(repr(n) for n in near)}" if near else
            f"its {len(header)} columns begin {', '.join(repr(h) for h in header[:6])}")
    raise LabError(where, f"{fname!r} has no column {col!r}; {hint}.")


def _numbers(cells: list[str], fname: str, where: str, place: Callable[[int], str]) -> np.ndarray:
    out = np.empty(len(cells))
    for i, v in enumerate(cells):
        try:
            out[i] = float(v) if v else math.nan
        except ValueError:
            raise LabError(where, f"{fname!r}, {place(i)}: {v!r} is not a number.") from None
    return out


def _matches(cell: str, want: Any) -> bool:
    if isinstance(want, str):
        return cell == want
    try:
        return float(cell) == float(want)
    except ValueError:
        return False


_Row = Callable[[int], str]
#: what a source reader returns: time [s], where the time comes from, how to name its sample k, and
#: per signal (values, unit, where in the file, how to name its sample k)
_Read = tuple[np.ndarray, str, _Row, dict[str, tuple[np.ndarray, str, str, _Row]]]


def _read_columns(src: dict[str, Any], path: Path, fname: str, where: str) -> _Read:
    comment = _text(src, "comment", where, '"#"', default="#")
    tspec = _table(src.get("time"), f"{where}.time", '{ column = "t_s", unit = "s" }') if "time" in src else None
    if tspec is None:
        raise LabError(where, 'the key \'time\' is missing; a columns source names its time column, e.g. '
                       'time = { column = "t_s", unit = "s" }.')
    _keys(tspec, ("column", "unit"), f"{where}.time", "the time column")
    tcol = _text(tspec, "column", f"{where}.time", '"t_s"')
    tunit = _text(tspec, "unit", f"{where}.time", '"s"')
    header, rows, lines = _read_text_table(path, fname, comment, where)

    def line(k: int) -> str:
        return f"line {lines[k]}"

    j = _column_index(header, tcol, fname, f"{where}.time.column")
    t = _numbers([r[j] for r in rows], fname, f"{where}.time", lambda i: f"line {lines[i]}, column {tcol!r}")
    t = t * to_si(f"1 {tunit}", "s", f"{where}.time.unit")
    out = {}
    for name, spec in _signal_specs(src, where, "columns").items():
        sw = f"{where}.signals.{name!r}"
        col = _text(spec, "column", sw, '"PS1_bar_c1789_acc130"')
        k = _column_index(header, col, fname, f"{sw}.column")
        vals = _numbers([r[k] for r in rows], fname, sw, lambda i, c=col: f"line {lines[i]}, column {c!r}")
        out[name] = (vals, _text(spec, "unit", sw, '"bar"'), f"column {col!r}", line)
    return t, f"{fname!r}, column {tcol!r}", line, out


def _read_rows(src: dict[str, Any], path: Path, fname: str, where: str) -> _Read:
    comment = _text(src, "comment", where, '"#"', default="#")
    prefix = _text(src, "samples", where, '"v"')
    rate = to_si(src["rate"], "Hz", f"{where}.rate") if "rate" in src else None
    if rate is None:
        raise LabError(where, 'the key \'rate\' is missing; a rows source gives its sample rate, e.g. rate = "10 Hz".')
    if rate <= 0:
        raise LabError(f"{where}.rate", f"{src['rate']!r}: the sample rate must be positive.")
    t0 = to_si(src.get("start_time", "0 s"), "s", f"{where}.start_time")
    header, rows, lines = _read_text_table(path, fname, comment, where)
    pat = re.compile(rf"^{re.escape(prefix)}(\d+)$")
    index: dict[int, int] = {}
    for j, h in enumerate(header):
        if m := pat.match(h):
            if int(m.group(1)) in index:
                raise LabError(f"{where}.samples", f"{fname!r} has two sample columns for index {m.group(1)} "
                               f"({header[index[int(m.group(1))]]!r} and {h!r}); each sample must come once.")
            index[int(m.group(1))] = j
    if not index:
        raise LabError(f"{where}.samples", f"{fname!r} has no column {prefix}0, {prefix}1 ...; its columns begin "
                       f"{', '.join(repr(h) for h in header[:8])}.")
    missing = sorted(set(range(max(index) + 1)) - set(index))
    if missing:
        raise LabError(f"{where}.samples", f"{fname!r} has sample columns up to {prefix}{max(index)} but no "
                       f"{prefix}{missing[0]}; the samples must be {prefix}0, {prefix}1 ... with none missing.")
    scols = [index[k] for k in range(len(index))]

    def column(k: int) -> str:
        return f"column {prefix}{k}"

    labels = [h for j, h in enumerate(header) if j not in set(scols)]
    t = t0 + np.arange(len(scols)) / rate
    out = {}
    for name, spec in _signal_specs(src, where, "rows").items():
        sw = f"{where}.signals.{name!r}"
        sel = _table(spec.get("select"), f"{sw}.select", '{ cycle = 1790, sensor = "FS1" }') if "select" in spec \
            else None
        if not sel:
            raise LabError(sw, 'the key \'select\' is missing or empty; name the row by its labels, e.g. '
                           'select = { cycle = 1790, sensor = "FS1" }.')
        for key, want in sel.items():
            if key not in labels:
                raise LabError(f"{sw}.select", f"{fname!r} has no label column {key!r}{_close(key, labels)}; its "
                               f"label columns are {', '.join(labels)}.")
            if isinstance(want, bool) or not isinstance(want, (str, int, float)):
                raise LabError(f"{sw}.select.{key}", f"got {want!r}; expected a number or text to compare with the "
                               f"column {key!r}.")
        cols = {key: _column_index(header, key, fname, f"{sw}.select") for key in sel}
        hits = [i for i, r in enumerate(rows) if all(_matches(r[cols[k]], w) for k, w in sel.items())]
        wanted = " and ".join(f"{k} = {w!r}" for k, w in sel.items())
        if not hits:
            seen = "; ".join(f"{k} has {', '.join(sorted({r[cols[k]] for r in rows}, key=_natural)[:12])}"
                             + (" ..." if len({r[cols[k]] for r in rows}) > 12 else "") for k in sel)
            raise LabError(f"{sw}.select", f"no row of {fname!r} has {wanted}; of its {len(rows)} rows, {seen}.")
        if len(hits) > 1:
            differ = [h for h in labels if h not in sel and len({rows[i][header.index(h)] for i in hits}) > 1]
            raise LabError(f"{sw}.select", f"{len(hits)} rows of {fname!r} have {wanted} (lines "
                           f"{', '.join(str(lines[i]) for i in hits[:10])}); select must match one row"
                           + (f" -- add one of {', '.join(differ)}." if differ else
                              " -- these rows have the same labels."))
        i = hits[0]
        row = rows[i]
        vals = _numbers([row[j] for j in scols], fname, sw, lambda k, n=lines[i]: f"line {n}, column {prefix}{k}")
        out[name] = (vals, _text(spec, "unit", sw, '"l/min"'), f"line {lines[i]} ({wanted})", column)
    return t, f"{fname!r}, time {prefix}k = {src.get('start_time', '0 s')} + k / ({src['rate']})", column, out


def _natural(text: str) -> tuple[float, str]:
    try:
        return (float(text), "")
    except ValueError:
        return (math.inf, text)


def _signal_specs(src: dict[str, Any], where: str, layout: str) -> dict[str, dict[str, Any]]:
    example = '{ column = "PS1_bar_c1789_acc130", unit = "bar" }' if layout == "columns" else \
        '{ select = { cycle = 1790, sensor = "FS1" }, unit = "l/min" }'
    sigs = _table(src.get("signals"), f"{where}.signals", f'{{ "hpu.pressure" = {example} }}') if "signals" in src \
        else None
    if not sigs:
        raise LabError(where, f"names no signals; add [data.source.signals] with e.g. \"hpu.pressure\" = {example}.")
    out = {}
    for name, spec in sigs.items():
        sw = f"{where}.signals.{name!r}"
        spec = _table(spec, sw, example)
        _keys(spec, _SIGNAL_KEYS[layout], sw, f"a signal of a {layout} source")
        if "unit" not in spec:
            raise LabError(sw, f"the key 'unit' is missing; give the unit the file uses, e.g. {example} "
                           f"(no unit is ever assumed).")
        out[name] = spec
    return out


def _from_description(path: Path, lab: Lab, min_samples: int) -> Measurements:
    """Read the data a TOML data description points at (module docstring)."""
    desc = str(path)
    try:
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise LabError(desc, f"is not a valid TOML data description ({exc}).") from None
    _keys(doc, ("data",), desc, "the data description")
    data = _table(doc.get("data"), f"{desc}: data", "[data] with [[data.source]] tables") if "data" in doc else None
    if data is None:
        raise LabError(desc, "has no [data] table; a data description starts with [data] and [[data.source]].")
    _keys(data, _DATA_KEYS, f"{desc}: data", "[data]")
    note = _text(data, "description", f"{desc}: data", '"ZeMA cycle 1789"', default="")
    start = to_si(data["start"], "s", f"{desc}: data.start") if "start" in data else -math.inf
    stop = to_si(data["stop"], "s", f"{desc}: data.stop") if "stop" in data else math.inf
    if not start < stop:
        raise LabError(f"{desc}: data.stop", f"the window {data['start']!r} .. {data['stop']!r} is empty; "
                       f"stop must come after start.")
    sources = data.get("source")
    if not isinstance(sources, list) or not sources:
        raise LabError(f"{desc}: data", "has no [[data.source]]; add one per data file.")
    t_main: np.ndarray | None = None
    signals: dict[str, np.ndarray] = {}
    times: dict[str, np.ndarray] = {}
    origin: dict[str, str] = {}
    units: dict[str, str] = {}
    files = []
    for n, src in enumerate(sources, start=1):
        where = f"{desc}: data.source[{n}]"
        src = _table(src, where, '[[data.source]] with file = "data.csv"')
        layout = _text(src, "layout", where, '"columns"', default="columns")
        if layout not in _SOURCE_KEYS:
            raise LabError(f"{where}.layout", f"{layout!r} is not a layout{_close(layout, tuple(_SOURCE_KEYS))}; "
                           f"expected \"columns\" (one column per signal) or \"rows\" (one row per record).")
        _keys(src, _SOURCE_KEYS[layout], where, f"a {layout} source")
        fname = _text(src, "file", where, '"data.csv"')
        fpath = Path(fname) if Path(fname).is_absolute() else path.parent / fname
        reader = _read_columns if layout == "columns" else _read_rows
        t_all, tname, trow, cols = reader(src, fpath, fname, where)
        _check_time_finite(t_all, f"{where}: {tname}", trow)   # a NaN time cannot be placed in the window
        keep = np.flatnonzero((t_all >= start) & (t_all <= stop))
        if keep.size < min_samples and keep.size < t_all.size:
            raise LabError(where, f"{fname!r} has {keep.size} samples in the window {data.get('start', 'the start')}"
                           f" .. {data.get('stop', 'the end')} (its time runs from {t_all[0]:g} s to "
                           f"{t_all[-1]:g} s); at least {min_samples} are needed.")
        t = t_all[keep]
        _check_time(t, f"{where}: {tname}", min_samples, lambda i, k=keep, r=trow: r(int(k[i])))
        files.append(fname)
        same = t_main is None or (t.size == t_main.size and float(np.max(np.abs(t - t_main), initial=0.0))
                                  <= 1e-9 * float(np.median(np.diff(t_main))))
        if t_main is None:
            t_main = t
        for name, (vals, unit, place, row) in cols.items():
            sw = f"{where}.signals.{name!r}"
            if name in signals:
                raise LabError(sw, f"the signal {name!r} is already read from {origin[name]}; name each signal once.")
            signals[name] = _convert(name, vals[keep], unit, lab, f"{sw} ({fname!r}, {place})",
                                     lambda i, k=keep, r=row: r(int(k[i])))
            origin[name] = f"{fname!r}, {place}"
            units[name] = unit
            if not same:
                times[name] = t
    assert t_main is not None
    window = ""
    if "start" in data or "stop" in data:
        window = (f"; cropped to {data.get('start', 'the start')} .. {data.get('stop', 'the end')} "
                  f"({t_main[0]:g} s .. {t_main[-1]:g} s on the main time base)")
    text = f"{desc}" + (f" ({note})" if note else "") + f": {', '.join(files)}{window}"
    return Measurements(t_main, signals, text, times, units)



def read_measurements(src: str | Path | Any, lab: Lab, min_samples: int = 20) -> Measurements:
    """Read measured data from a CSV, .mat or data-description (.toml) path, or a pandas DataFrame.

    See the module docstring for each form.  Raises :class:`~linhydro.errors.LabError` on bad data.
    """
    if hasattr(src, "columns") and hasattr(src, "to_numpy"):       # a DataFrame
        header = [str(c) for c in src.columns]
        rows = [[str(v) for v in row] for row in src.to_numpy().tolist()]
        return _from_table(header, rows, lab, "DataFrame", min_samples)
    p = Path(src)
    if not p.is_file():
        raise LabError("--data", f"the data file {str(p)!r} does not exist.")
    if p.suffix.lower() == ".toml":
        return _from_description(p, lab, min_samples)
    if p.suffix.lower() == ".mat":
        from scipy.io import loadmat

        mat = {k: v for k, v in loadmat(p).items() if not k.startswith("__")}
        tkey = "time" if "time" in mat else "t" if "t" in mat else None
        if tkey is None:
            raise LabError(str(p), "has no 'time' (or 't') vector.")
        try:
            t = np.asarray(mat.pop(tkey), dtype=float).ravel()
        except (TypeError, ValueError):
            raise LabError(f"{p}: variable {tkey!r}", "expected a numeric time vector in seconds.") from None
        cols, origin = {}, {}
        for k, v in mat.items():
            parts = k.split("__")
            if len(parts) != 3:
                raise LabError(f"{p}: variable {k!r}",
                               "expected a name <point>__<quantity>__<unit>, e.g. lf2__position__mm.")
            try:
                vals = np.asarray(v, dtype=float).ravel()
            except (TypeError, ValueError):
                raise LabError(f"{p}: variable {k!r}", f"holds {type(v).__name__} data of dtype "
                               f"{getattr(v, 'dtype', '?')}; expected a numeric vector.") from None
            if vals.size != t.size:
                raise LabError(f"{p}: variable {k!r}", f"has {vals.size} values; time has {t.size}.")
            name = f"{parts[0]}.{parts[1]}"
            if name in cols:
                raise LabError(f"{p}: variable {k!r}", f"a second variable for the signal {name!r}; keep one.")
            cols[name] = (vals, parts[2].replace("_per_", "/"))
            origin[name] = f"variable {k!r}"
        return _assemble(t, cols, lab, str(p), min_samples, origin, f"variable {tkey!r}",
                         lambda i: f"sample {i + 1}")
    with p.open(newline="", encoding="utf-8-sig") as fh:       # -sig: a spreadsheet's byte-order mark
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
