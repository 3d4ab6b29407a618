"""Design and check targets as users write them: ``"lf2 error < 1 %"``, ``"lf2 ripple < 10 psi"``,
``"lf2 attenuation >= 20 dB at 20 Hz"``, ``"all error < 1 %"`` (every frame that runs a sine or a
profile; for a ripple, every sine frame; the worst decides).

One parser serves ``linhydro design --target`` and ``linhydro check --target``; :meth:`Target.measure`
is the one place that says which measured figure a target reads, and :func:`judge` the one place
that writes a verdict into a check report.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, replace
from typing import Any

from linhydro.errors import LabError
from linhydro.lab import Lab
from linhydro.units import to_si

__all__ = ["Target", "parse_target", "judgeable", "judge"]

_ERR = re.compile(r"^\s*(?P<lf>[\w-]+)\s+error\s*<\s*(?P<v>[0-9.eE+-]+)\s*%\s*$")
_RIP = re.compile(r"^\s*(?P<lf>[\w-]+)\s+ripple\s*<\s*(?P<v>.+?)\s*$")
_ATT = re.compile(r"^\s*(?P<lf>[\w-]+)\s+attenuation\s*>=?\s*(?P<v>[0-9.eE+-]+)\s*dB\s+at\s+(?P<f>.+?)\s*$")
_BARE = re.compile(r"^\s*(?P<v>[0-9.eE+-]+)\s*%?\s*$")

#: relative slack when matching an attenuation target's frequency to the frame's ripple frequency
_FREQ_RTOL = 0.01


@dataclass(frozen=True)
class Target:
    """What a design must achieve at the disturbed loadframe ``loadframe``.

    ``kind`` is "error" (tracking error, % of command amplitude, both signs), "ripple" (pressure
    ripple amplitude at the loadframe [Pa]) or "attenuation" (of the ripple at ``frequency`` [Hz],
    relative to the lab without the design [dB]).  ``every`` (``"all error < 1 %"``): the target
    holds at every frame it can read, and ``loadframe`` is ``"all"``.
    """

    kind: str
    loadframe: str
    value: float
    frequency: float | None = None
    text: str = ""
    every: bool = False

    def judged_frames(self, frames: dict[str, dict[str, Any]]) -> list[str]:
        """The frames of a check report this target reads: its own, or for ``all`` every one that
        has the measure (a ripple only at a sine frame)."""
        if not self.every:
            return [self.loadframe]
        if self.kind == "error":
            return list(frames)
        return [n for n, m in frames.items() if m.get("ripple_amplitude") is not None]

    def worst_frame(self, frames: dict[str, dict[str, Any]], reference_ripple: float | None = None) -> str:
        """The frame whose measure is furthest from (or least inside) the target."""
        names = self.judged_frames(frames)
        if not names:
            raise LabError("--target", f"{self.text!r}: no frame runs a sine, so there is no ripple to judge.")

        def margin(name: str) -> float:
            one = replace(self, loadframe=name, every=False)
            return one.margin(one.measure(frames, reference_ripple))

        return min(names, key=margin)

    def met(self, measured: float) -> bool:
        """Whether a measured value (|error| %, ripple Pa, attenuation dB as a positive number) meets it."""
        return measured < self.value if self.kind in ("error", "ripple") else measured >= self.value

    def margin(self, measured: float) -> float:
        """How far ``measured`` is inside the target (positive) or outside it (negative), in the target's unit."""
        return self.value - measured if self.kind in ("error", "ripple") else measured - self.value

    def measure(self, frames: dict[str, dict[str, Any]], reference_ripple: float | None = None) -> float:
        """The figure this target reads from a check report's per-frame measures.

        Parameters
        ----------
        frames : dict
            ``report["frames"]`` of :func:`nonlinear.check.run_check`: loadframe -> its own measures.
        reference_ripple : float, optional
            The same frame's ripple amplitude [Pa] in the lab the design starts from; needed for
            an attenuation (20 log10 of reference over this ripple).

        Returns
        -------
        float
            |error| in %, ripple in Pa, or attenuation in dB.

        Raises
        ------
        LabError
            The frame is not among the measured (sine) frames, an attenuation has no reference, or
            its frequency is not the frame's ripple frequency.
        """
        if self.every:
            worst = self.worst_frame(frames, reference_ripple)
            return replace(self, loadframe=worst, every=False).measure(frames, reference_ripple)
        if self.loadframe not in frames:
            raise LabError("--target", f"{self.text!r}: {self.loadframe!r} runs no sine or profile, so it has no "
                           "ripple or tracking error to judge; the frames that do are " + ", ".join(frames) + ".")
        m = frames[self.loadframe]
        if self.kind == "error":
            return float(m["max_abs_error_percent"])
        if m.get("ripple_amplitude") is None:
            raise LabError("--target", f"{self.text!r}: {self.loadframe!r} runs a recorded profile, which has no "
                           "ripple frequency of its own; judge it by its error.")
        if self.kind == "ripple":
            return float(m["ripple_amplitude"])
        f_rip = m["ripple_frequency"]
        if abs(self.frequency - f_rip) > _FREQ_RTOL * f_rip:
            raise LabError("--target", f"{self.text!r}: {self.loadframe}'s ripple is at {f_rip:g} Hz (twice its "
                           f"sine), so there is nothing to attenuate at {self.frequency:g} Hz.")
        if reference_ripple is None:
            raise LabError("--target", f"{self.text!r}: an attenuation compares a design with the lab it starts "
                           "from; `check` judges one lab, so give it an error or ripple target.")
        rip = float(m["ripple_amplitude"])
        return math.inf if rip <= 0 else 20.0 * math.log10(reference_ripple / rip)

    def describe(self, measured: float) -> str:
        """``measured`` and the margin in words, e.g. ``0.42 % against < 1 % (0.58 points to spare)``."""
        from linhydro.units import dual

        m = self.margin(measured)
        word = "to spare" if m >= 0 else "short"
        if self.kind == "error":
            return f"{measured:.3g} % against < {self.value:g} % ({abs(m):.3g} percentage points {word})"
        if self.kind == "ripple":
            return (f"{dual(measured, 'pressure', 3)} against < {dual(self.value, 'pressure', 3)} "
                    f"({dual(abs(m), 'pressure', 3)} {word})")
        return f"{measured:.3g} dB against >= {self.value:g} dB ({abs(m):.3g} dB {word})"


def parse_target(text: str, lab: Lab, default_loadframe: str | None = None) -> Target:
    """Read a target; the loadframe must be one of the lab's.

    Parameters
    ----------
    text : str
        ``"<frame> error < N %"``, ``"<frame> ripple < P"`` (P with a pressure unit) or
        ``"<frame> attenuation >= N dB at F"`` (F with a frequency unit).  With
        ``default_loadframe`` a bare number ``"N"`` (or ``"N %"``) means ``"<default> error < N %"``
        (``linhydro check --target 1``).
    lab : Lab
        The lab whose loadframes the target may name.
    default_loadframe : str, optional
        The frame a bare number refers to.

    Returns
    -------
    Target

    Raises
    ------
    LabError
        The text matches none of the forms, a unit is wrong, or the loadframe is unknown.
    """
    if default_loadframe is not None and _BARE.match(text or ""):
        text = f"{default_loadframe} error < {_BARE.match(text).group('v')} %"
    for rx, kind in ((_ERR, "error"), (_ATT, "attenuation"), (_RIP, "ripple")):
        m = rx.match(text)
        if not m:
            continue
        lf = m.group("lf")
        every = lf == "all" and "all" not in [x.name for x in lab.loadframes]
        if every and kind == "attenuation":
            raise LabError("--target", f"{text!r}: an attenuation is read at one frame's own ripple frequency; "
                           "name the frame.")
        if not every and lf not in [x.name for x in lab.loadframes]:
            have = ", ".join(x.name for x in lab.loadframes) or "no loadframes"
            raise LabError("--target", f"{text!r} names the loadframe {lf!r}; the lab has {have}.")
        try:
            v = float(m.group("v")) if kind != "ripple" else None
        except ValueError:
            raise LabError("--target", f"{text!r}: {m.group('v')!r} is not a number.") from None
        if kind == "error":
            if not 0 < v < 100:
                raise LabError("--target", f"{text!r}: the error bound must be between 0 and 100 %.")
            return Target("error", lf, v, text=text, every=every)
        if kind == "ripple":
            p = to_si(m.group("v"), "Pa", "--target")
            if p <= 0:
                raise LabError("--target", f"{text!r}: the ripple bound must be positive.")
            return Target("ripple", lf, p, text=text, every=every)
        f = to_si(m.group("f"), "Hz", "--target")
        if f <= 0:
            raise LabError("--target", f"{text!r}: the frequency must be positive.")
        return Target("attenuation", lf, v, f, text)
    raise LabError("--target", f"{text!r} is not a target; write e.g. \"lf2 error < 1 %\", "
                   "\"lf2 ripple < 10 psi\" or \"lf2 attenuation >= 20 dB at 20 Hz\".")


def judgeable(target: Target, lab: Lab, reference: bool) -> Target:
    """Check before any simulation that ``lab``'s run can be judged by ``target``; return it.

    Parameters
    ----------
    target : Target
        The parsed target.
    lab : Lab
        The lab to be run, with the scenario's commands; the target's frame must run a sine, or for
        an error target a sine or a recorded profile.
    reference : bool
        Whether a reference lab is at hand (``design``: the base lab; ``check``: none), which an
        attenuation needs.

    Raises
    ------
    LabError
        The frame runs no precise command (a ripple or attenuation: no sine), an attenuation has
        no reference, or its frequency is not twice the frame's sine frequency (where the frame's
        ripple is).
    """
    from linhydro.commands import Profile, Sine, Sweep

    if target.every:
        ok = [x.name for x in lab.loadframes
              if isinstance(x.command, Sine) or (target.kind == "error" and isinstance(x.command, Profile))]
        if not ok:
            raise LabError("--target", f"{target.text!r}: no frame runs a sine" + (" or a profile"
                           if target.kind == "error" else "") + " in this scenario, so there is nothing to judge.")
        return target
    lf = lab.loadframe(target.loadframe)
    if target.kind == "error" and isinstance(lf.command, Profile):
        return target
    if not isinstance(lf.command, Sine):
        ok = [x.name for x in lab.loadframes if isinstance(x.command, Sine | Profile)]
        if isinstance(lf.command, Profile):
            what = "a sweep" if isinstance(lf.command, Sweep) else "a recorded profile"
            raise LabError("--target", f"{target.text!r}: {lf.name!r} runs {what}, which has no ripple "
                           "frequency of its own; judge it by its error.")
        raise LabError("--target", f"{target.text!r}: {lf.name!r} runs no sine or profile, so it has no ripple or "
                       "tracking error to judge; the frames that do are " + (", ".join(ok) or "none") + ".")
    if target.kind == "attenuation":
        f_rip = 2.0 * lf.command.frequency
        target.measure({lf.name: {"ripple_frequency": f_rip, "ripple_amplitude": 1.0}},
                       1.0 if reference else None)
    return target


def judge(target: Target, report: dict[str, Any], reference_ripple: float | None = None) -> dict[str, Any]:
    """Write ``target``'s verdict into a :func:`nonlinear.check.run_check` report (in place) and return it.

    ``report["target"]`` becomes the target's text, kind, frame, bound (SI, dB for attenuation),
    the measured value and the margin; ``report["pass"]`` whether it is met.
    """
    measured = target.measure(report["frames"], reference_ripple)
    frame = target.worst_frame(report["frames"], reference_ripple) if target.every else target.loadframe
    report["target"] = {"text": target.text, "kind": target.kind, "loadframe": target.loadframe, "frame": frame,
                        "value": target.value, "frequency": target.frequency, "measured": measured,
                        "margin": target.margin(measured)}
    report["pass"] = bool(target.met(measured))
    return report
