"""Design targets as users write them: ``"lf2 error < 1 %"``, ``"lf2 ripple < 10 psi"``,
``"lf2 attenuation >= 20 dB at 20 Hz"``."""

from __future__ import annotations

import re
from dataclasses import dataclass

from linhydro.errors import LabError
from linhydro.lab import Lab
from linhydro.units import to_si

__all__ = ["Target", "parse_target"]

_ERR = re.compile(r"^\s*(?P<lf>[\w-]+)\s+error\s*<\s*(?P<v>[0-9.eE+-]+)\s*%\s*$")
_RIP = re.compile(r"^\s*(?P<lf>[\w-]+)\s+ripple\s*<\s*(?P<v>.+?)\s*$")
_ATT = re.compile(r"^\s*(?P<lf>[\w-]+)\s+attenuation\s*>=?\s*(?P<v>[0-9.eE+-]+)\s*dB\s+at\s+(?P<f>.+?)\s*$")


@dataclass(frozen=True)
class Target:
    """What a design must achieve at the disturbed loadframe ``loadframe``.

    ``kind`` is "error" (tracking error, % of command amplitude, both signs), "ripple" (pressure
    ripple amplitude at the loadframe [Pa]) or "attenuation" (of the ripple at ``frequency`` [Hz],
    relative to the lab without the design [dB]).
    """

    kind: str
    loadframe: str
    value: float
    frequency: float | None = None
    text: str = ""

    def met(self, measured: float) -> bool:
        """Whether a measured value (|error| %, ripple Pa, attenuation dB as a positive number) meets it."""
        return measured < self.value if self.kind in ("error", "ripple") else measured >= self.value


def parse_target(text: str, lab: Lab) -> Target:
    """Read a target; the loadframe must be one of the lab's.

    Raises
    ------
    LabError
        The text matches none of the three forms, a unit is wrong, or the loadframe is unknown.
    """
    for rx, kind in ((_ERR, "error"), (_ATT, "attenuation"), (_RIP, "ripple")):
        m = rx.match(text)
        if not m:
            continue
        lf = m.group("lf")
        if lf not in [x.name for x in lab.loadframes]:
            have = ", ".join(x.name for x in lab.loadframes) or "no loadframes"
            raise LabError("--target", f"{text!r} names the loadframe {lf!r}; the lab has {have}.")
        if kind == "error":
            v = float(m.group("v"))
            if not 0 < v < 100:
                raise LabError("--target", f"{text!r}: the error bound must be between 0 and 100 %.")
            return Target("error", lf, v, text=text)
        if kind == "ripple":
            return Target("ripple", lf, to_si(m.group("v"), "Pa", "--target"), text=text)
        return Target("attenuation", lf, float(m.group("v")), to_si(m.group("f"), "Hz", "--target"), text)
    raise LabError("--target", f"{text!r} is not a target; write e.g. \"lf2 error < 1 %\", "
                   "\"lf2 ripple < 10 psi\" or \"lf2 attenuation >= 20 dB at 20 Hz\".")
