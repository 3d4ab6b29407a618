"""A lab file for a lab that has no file yet: the wizard's questions, answered in the user's units.

:func:`ask_new_lab` asks for the pump, the oil, the frames (each with the line that feeds it, its
actuator, its valve and its test command) and the accumulators already in the lab; :func:`lab_text`
writes the answers as a commented lab file the user can edit; the file is read back through the
normal parser (:func:`linhydro.lab.load_lab`), so every value is checked as any lab file's is.

What a new user cannot be expected to know is filled in and said so in the file:

- the pump's compensator gains: the seed's HPU (thesis Table 2.2: kp = 4.8e-10 m^3/(s Pa) on
  30 gpm, i.e. full flow at a 570 psi error, ki/kp = 20.8 /s) scaled to the pump's flow;
- the frames' position loop: the seed's calibrated kp = 88 /m, ki = 0.088 /(m s)
  (``seed_baseline``'s [[choice]] on the gains);
- servo-valves rated at 1000 psi drop (the usual rating, 70 bar); the rod's mass and viscous
  friction those of the seed's Landmark frame (23.2 kg, 2000 N s/m on 5148 mm^2) scaled by the
  piston area -- a rule of thumb, to be replaced by the frame's datasheet.

The frames sit in a chain, as lines along a lab's wall do: each frame's line starts at the pump
or at a frame named earlier (the answer says which).
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import click

from linhydro.errors import LabError
from linhydro.units import to_si

__all__ = ["FrameAnswers", "LabAnswers", "lab_text", "parse_command", "ask_new_lab"]

#: the seed's HPU compensator (thesis Table 2.2) per m^3/s of pump flow, and its ki/kp
SEED_PUMP_KP_PER_FLOW = 4.8e-10 / 1.893e-3      # (m^3/(s Pa)) / (m^3/s)
SEED_PUMP_KI_OVER_KP = 1e-8 / 4.8e-10           # 1/s
#: the seed's Landmark frames (seed_baseline: 23.2 kg rod, 2000 N s/m, on 5.148e-3 m^2), per m^2 of piston
SEED_ROD_MASS_PER_AREA = 23.2 / 5.148e-3        # kg/m^2
SEED_FRICTION_PER_AREA = 2000.0 / 5.148e-3      # (N s/m)/m^2


@dataclass
class FrameAnswers:
    """One frame's answers (SI, as parsed; ``*_text`` the user's own words, kept for the file)."""

    name: str
    fed_from: str
    line_length: str
    line_diameter: str
    piston_area: str
    stroke: str
    valve_flow: str
    command: dict[str, Any]
    accumulator: str | None = None
    precharge: str = "1000 psi"


@dataclass
class LabAnswers:
    """The whole lab's answers."""

    name: str
    set_pressure: str
    max_flow: str
    viscosity_grade: float
    frames: list[FrameAnswers] = field(default_factory=list)


_CMD = re.compile(r"^\s*(step|sine|hold)\b\s*(.*?)\s*$", re.IGNORECASE)


def parse_command(text: str, field_name: str = "command") -> dict[str, Any]:
    """``"step 50 mm at 2 s"``, ``"sine 3 mm at 10 Hz"`` or ``"hold"`` -> a lab file's command table.

    Raises
    ------
    LabError
        Anything else, or a quantity of the wrong dimension.
    """
    m = _CMD.match(text or "")
    if not m:
        raise LabError(field_name, f"got {text!r}; write \"step 50 mm at 2 s\", \"sine 3 mm at 10 Hz\" or \"hold\".")
    kind, rest = m.group(1).lower(), m.group(2)
    if kind == "hold":
        if rest:
            raise LabError(field_name, f"got {text!r}; \"hold\" takes nothing after it.")
        return {"kind": "hold"}
    parts = re.split(r"\s+(?:at|@)\s+|\s*@\s*", rest, maxsplit=1)
    if len(parts) != 2:
        example = "step 50 mm at 2 s" if kind == "step" else "sine 3 mm at 10 Hz"
        raise LabError(field_name, f"got {text!r}; write {kind} AMOUNT at {'TIME' if kind == 'step' else 'FREQUENCY'}, "
                       f"e.g. \"{example}\".")
    amount, when = parts[0].strip(), parts[1].strip()
    to_si(amount, "m", f"{field_name} amplitude")
    if kind == "step":
        to_si(when, "s", f"{field_name} time")
        return {"kind": "step", "amplitude": amount, "time": when}
    to_si(when, "Hz", f"{field_name} frequency")
    return {"kind": "sine", "amplitude": amount, "frequency": when}


def _toml_inline(cmd: dict[str, Any]) -> str:
    return "{ " + ", ".join(f'{k} = "{v}"' for k, v in cmd.items()) + " }"


def lab_text(a: LabAnswers) -> str:
    """The answers as a commented lab file (module docstring says what is assumed, and the file too)."""
    q_max = to_si(a.max_flow, "m^3/s", "hpu.max_flow")
    kp = SEED_PUMP_KP_PER_FLOW * q_max
    ki = SEED_PUMP_KI_OVER_KP * kp
    L = [f"# {a.name}: written by `linhydro wizard` from your answers; edit it as any lab file.",
         "# Values marked 'assumed' are not from you: replace them with your datasheets' where you have them.",
         "",
         "[lab]",
         f'name = "{a.name}"',
         'description = "' + "; ".join(f"{f.name} {_describe(f.command)}" for f in a.frames) + '."',
         "",
         f"[fluid]                                  # ISO VG {a.viscosity_grade:g} mineral oil",
         'density = "870 kg/m^3"                  # assumed: a mineral oil at 40 C',
         'bulk_modulus = "1.4 GPa"                # assumed: effective, with a little entrained air',
         f'kinematic_viscosity = "{a.viscosity_grade:g} cSt"',
         "",
         "[hpu]                                    # pressure-compensated pump",
         'node = "hpu"',
         f'set_pressure = "{a.set_pressure}"',
         f'max_flow = "{a.max_flow}"',
         f'kp = "{kp:.3g} m^3/(s*Pa)"' + " " * 8 + "# assumed: the seed's HPU compensator scaled to this flow",
         f'ki = "{ki:.3g} m^3/(s^2*Pa)"' + " " * 6 + "# assumed: the seed's ki/kp (Table 2.2)",
         "",
         "[tank]",
         'pressure = "0 psi"',
         ""]
    for f in a.frames:
        L += ["[[line]]",
              f'name = "line_{f.name}"' + " " * max(1, 28 - len(f.name)) + f"# {f.fed_from} to {f.name}",
              f'from = "{f.fed_from}"',
              f'to = "{f.name}"',
              f'length = "{f.line_length}"',
              f'inner_diameter = "{f.line_diameter}"',
              ""]
    for f in a.frames:
        area = to_si(f.piston_area, "m^2", f"loadframe.{f.name}.piston_area")
        L += ["[[loadframe]]",
              f'name = "{f.name}"',
              f'node = "{f.name}"',
              f'piston_area = "{f.piston_area}"',
              f'stroke = "{f.stroke}"',
              f'rod_mass = "{max(2.0, SEED_ROD_MASS_PER_AREA * area):.3g} kg"' + " " * 20 + "# assumed: the seed's "
              "Landmark frame's rod scaled by piston area",
              f'viscous_friction = "{SEED_FRICTION_PER_AREA * area:.3g} N*s/m"' + " " * 12 + "# assumed: the "
              "seed's seal friction scaled by piston area",
              f'valve_rated_flow = "{f.valve_flow}"',
              'valve_rated_pressure_drop = "1000 psi"   # assumed: the usual servo-valve rating (70 bar)',
              'kp = "88 1/m"                           # assumed: the seed\'s calibrated position gain',
              'ki = "0.088 1/(m*s)"',
              f"command = {_toml_inline(f.command)}",
              ""]
    for f in a.frames:
        if f.accumulator:
            L += ["[[accumulator]]",
                  f'name = "acc_{f.name}"',
                  f'node = "{f.name}"',
                  f'volume = "{f.accumulator}"',
                  f'precharge = "{f.precharge}"',
                  ""]
    return "\n".join(L)


def _describe(cmd: dict[str, Any]) -> str:
    if cmd["kind"] == "step":
        return f"steps {cmd['amplitude']} at {cmd['time']}"
    if cmd["kind"] == "sine":
        return f"runs a {cmd['frequency']}, {cmd['amplitude']} sine"
    return "holds"


def _quantity(unit: str, name: str) -> Callable[[str], str]:
    def check(value: str) -> str:
        v = value.strip()
        if to_si(v, unit, name) <= 0:
            raise LabError(name, f"got {value!r}; it must be positive.")
        return v
    return check


def ask_new_lab(ask: Callable[[str, str, Callable[[str], Any]], Any]) -> Path:
    """Ask for a new lab (module docstring), write it and return its path.

    Parameters
    ----------
    ask : callable
        ``ask(question, default, parse)``: prompts until ``parse`` accepts (the wizard's ``_ask``).
    """
    name = ask("Lab name", "My lab", lambda v: v.strip() or "My lab")
    p_set = ask("Supply pressure", "3000 psi", _quantity("Pa", "hpu.set_pressure"))
    q_max = ask("Pump flow (rated)", "30 gpm", _quantity("m^3/s", "hpu.max_flow"))

    def grade(v: str) -> float:
        try:
            g = float(v)
        except ValueError:
            raise LabError("fluid.viscosity_grade", f"got {v!r}; give the ISO VG number, e.g. 46.") from None
        if not 2 <= g <= 1500:
            raise LabError("fluid.viscosity_grade", f"got {v!r}; ISO viscosity grades run from 2 to 1500.")
        return g

    vg = ask("Oil viscosity grade (ISO VG)", "46", grade)

    def count(v: str) -> int:
        try:
            n = int(v)
        except ValueError:
            raise LabError("loadframes", f"got {v!r}; give a whole number of loadframes.") from None
        if not 2 <= n <= 12:
            raise LabError("loadframes", f"got {n}; crosstalk needs at least 2 loadframes (and this wizard asks for "
                           "at most 12).")
        return n

    n = ask("How many loadframes share the pump", "2", count)
    answers = LabAnswers(name, p_set, q_max, vg)
    taken = {"hpu"}
    for i in range(n):
        default_name = f"frame{chr(ord('A') + i)}"

        def frame_name(v: str) -> str:
            v = v.strip()
            if not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", v):
                raise LabError("loadframe.name", f"got {v!r}; a name starts with a letter and has letters, digits "
                               "and _ only.")
            if v.lower() in {t.lower() for t in taken}:
                raise LabError("loadframe.name", f"{v!r} is taken (names are compared without regard to case).")
            return v

        fname = ask(f"Loadframe {i + 1}: name", default_name, frame_name)
        known = sorted(taken, key=lambda t: (t != "hpu", t))

        def source(v: str, known: list[str] = known) -> str:
            for t in taken:
                if t.lower() == v.strip().lower():
                    return t
            raise LabError("line.from", f"got {v!r}; its line starts at one of {', '.join(known)}.")

        prev = answers.frames[-1].name if answers.frames else "hpu"
        fed = ask(f"  {fname}: its line starts at ({', '.join(known)})", prev, source)
        length = ask(f"  {fname}: line length from {fed}", "8 m", _quantity("m", "line.length"))
        dia = ask(f"  {fname}: line inner diameter", "1 in", _quantity("m", "line.inner_diameter"))
        area = ask(f"  {fname}: piston area (net, each side)", "8 in^2", _quantity("m^2", "loadframe.piston_area"))
        stroke = ask(f"  {fname}: stroke (full)", "150 mm", _quantity("m", "loadframe.stroke"))
        vq = ask(f"  {fname}: servo-valve rated flow", "15 gpm", _quantity("m^3/s", "loadframe.valve_rated_flow"))
        cmd = ask(f"  {fname}: its test command (step 50 mm at 2 s / sine 3 mm at 10 Hz / hold)",
                  "step 50 mm at 2 s" if i == 0 else "sine 2 mm at 10 Hz", parse_command)

        def accumulator(v: str) -> str | None:
            if v.strip().lower() in ("", "none", "no"):
                return None
            return _quantity("m^3", "accumulator.volume")(v)

        acc = ask(f"  {fname}: accumulator already at the frame (volume, or none)", "none", accumulator)
        pre = ask(f"  {fname}: its precharge", "1000 psi", _quantity("Pa", "accumulator.precharge")) if acc else ""
        answers.frames.append(FrameAnswers(fname, fed, length, dia, area, stroke, vq, cmd, acc, pre or "1000 psi"))
        taken.add(fname)
    if not any(f.command["kind"] == "sine" for f in answers.frames):
        raise LabError("command", "no frame runs a sine, so there is no tracking to protect; give one a sine.")
    text = lab_text(answers)
    import tomllib

    from linhydro.lab import lab_from_dict, load_lab

    lab_from_dict(tomllib.loads(text))     # checked as any lab file is, before anything is written

    def where(v: str) -> Path:
        path = Path(v.strip() or "my_lab.toml")
        if path.suffix != ".toml":
            raise LabError("lab file", f"got {v!r}; a lab file ends in .toml.")
        if not path.resolve().parent.is_dir():
            raise LabError("lab file", f"the folder {str(path.resolve().parent)!r} does not exist.")
        return path

    while True:
        path = ask("Write the lab file to", "my_lab.toml", where)
        if not path.exists() or click.confirm(f"{path} exists. Overwrite it?", default=False):
            break
    path.write_text(text, encoding="utf-8")
    load_lab(path)
    click.echo(f"wrote {path} (edit it to refine; the wizard goes on with it)")
    return path
