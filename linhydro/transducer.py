"""How a measured signal relates to the modelled one: a transducer's lag, delay and offset.

A lab file may say, per measured signal, what its transducer does::

    [[transducer]]
    signal = "ps1.pressure"
    lag = "5 ms"          # first-order time constant (the sensor and its filter)
    delay = "2 ms"        # dead time (sampling, a slow bus)
    offset = "0.1 bar"    # added to the true value

so that ``measured(t) = offset + (lag filter of the true value)(t - delay)``, with the filter
``tau dy/dt = x - y`` at rest at the start.  Only the comparison with data uses it (calibration,
synthetic data); the models of the hydraulics do not.  ``<point>.<quantity>`` names the signal
as the data do; in parameter paths it is written with ':' (``transducer.ps1:pressure.lag``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from linhydro.errors import LabError
from linhydro.params import Param, parse_params

__all__ = ["Transducer", "QUANTITY_UNITS", "apply_transducer", "path_name"]

#: SI unit of each quantity a measured signal may carry
QUANTITY_UNITS = {"pressure": "Pa", "flow": "m^3/s", "position": "m", "command": "m", "error": "m",
                  "velocity": "m/s"}


def path_name(signal: str) -> str:
    """The transducer's name in parameter paths: ``ps1.pressure`` -> ``ps1:pressure``."""
    return signal.replace(".", ":")


@dataclass(frozen=True)
class Transducer:
    """The transducer of one measured signal."""

    name: str
    signal: str
    lag: float
    delay: float
    offset: float

    PARAMS: ClassVar[tuple[Param, ...]] = (
        Param("lag", "s", "time", "First-order time constant of the transducer and its filter",
              default="0 s", inclusive=True),
        Param("delay", "s", "time", "Dead time between the true value and the recorded one",
              default="0 s", inclusive=True),
    )
    OFFSET: ClassVar[Param] = Param("offset", "", "dimensionless",
                                    "Added to the true value, in the signal's SI unit", minimum=None)
    OPTIONAL: ClassVar[tuple[Param, ...]] = (OFFSET,)

    @classmethod
    def from_table(cls, table: Mapping[str, object], path: str) -> Transducer:
        """Build from a ``[[transducer]]`` table (keys ``signal``, ``lag``, ``delay``, ``offset``)."""
        signal = table.get("signal")
        if not isinstance(signal, str) or signal.rpartition(".")[2] not in QUANTITY_UNITS:
            raise LabError(f"{path}.signal", f"got {signal!r}; expected <point>.<quantity> with quantity one of "
                           f"{', '.join(QUANTITY_UNITS)}, e.g. \"ps1.pressure\".")
        vals = parse_params(cls.PARAMS, {k: v for k, v in table.items() if k not in ("signal", "offset", "name")},
                            path)
        unit = QUANTITY_UNITS[signal.rpartition(".")[2]]
        offset = 0.0
        if "offset" in table:
            offset = Param("offset", unit, "dimensionless", "Offset", minimum=None).parse(table["offset"], path)
        name = table.get("name", path_name(signal))
        if name != path_name(signal):
            raise LabError(f"{path}.name", f"got {name!r}; a transducer is named by its signal ({path_name(signal)!r}),"
                           " or leave the name out.")
        return cls(name=name, signal=signal, offset=offset, **vals)


def apply_transducer(tr: Transducer, t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """What the transducer records of the true signal ``y`` on the uniform time base ``t``."""
    from scipy.signal import lfilter

    out = np.asarray(y, dtype=float)
    if tr.lag > 0 and t.size > 1:
        dt = float(t[1] - t[0])
        a = np.exp(-dt / tr.lag)                 # exact discretisation of tau dy/dt = x - y
        out = lfilter([1 - a], [1, -a], out, zi=[a * out[0]])[0]
    if tr.delay > 0:
        out = np.interp(t - tr.delay, t, out)    # held at the first value before the record starts
    return out + tr.offset
