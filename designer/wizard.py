"""``linhydro wizard``: the design questions asked one at a time in a terminal.

For a lab that has no file yet, answering ``new`` asks for the pump, the frames and their test
program instead and writes a commented lab file first (:mod:`designer.new_lab`).  Each answer is
checked as it is given (a wrong unit or an impossible value is explained and asked
again, through click's prompts); then the search runs with progress bars, the result table is
shown, and the wizard offers to write the design file and the report.  It is a thin layer over
:func:`designer.search.search` -- the same call ``linhydro design`` makes.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import click

from designer.candidates import METHODS
from designer.catalogue import load_catalogue
from designer.new_lab import ask_new_lab
from designer.output import result_text, write_design
from designer.search import search
from designer.targets import judgeable, parse_target
from linhydro.commands import Profile, Sine, Step
from linhydro.errors import LabError
from linhydro.lab import Lab, Scenario, list_examples, load_lab
from linhydro.units import to_si

__all__ = ["run_wizard"]


def _ask(text: str, default: str, parse: Callable[[str], Any]) -> Any:
    """Prompt until ``parse`` accepts the answer; its LabError message is shown and asked again."""
    def proc(value: str) -> Any:
        try:
            return parse(value)
        except LabError as exc:
            raise click.BadParameter(exc.message) from None
    return click.prompt(text, default=default, value_proc=proc)


def run_wizard() -> None:
    """Ask, search, show, offer to write (see module docstring)."""
    from nonlinear.check import apply_scenario, disturbers_of, resolve_scenario

    click.echo("linhydro wizard: size a crosstalk filter for your lab (Ctrl-C to stop).")
    click.echo(f"Built-in labs: {', '.join(list_examples())}; or answer 'new' to describe a lab that has no "
               "file yet.")
    lab_or_new = _ask("Lab (built-in name or TOML file)", "seed_baseline",
                      lambda v: "new" if v.strip().lower() == "new" else load_lab(v))
    lab: Lab = load_lab(ask_new_lab(_ask)) if lab_or_new == "new" else lab_or_new
    names = [lf.name for lf in lab.loadframes]

    def pick(value: str) -> str:
        for n in names:                     # names are matched without regard to case
            if n.lower() == value.strip().lower():
                return n
        raise LabError("loadframe", f"{value!r} is not a loadframe of this lab; choose one of {', '.join(names)}.")

    steps = [lf.name for lf in lab.loadframes if isinstance(lf.command, Step)]
    sines = [lf.name for lf in lab.loadframes if isinstance(lf.command, Sine | Profile)]
    disturber = _ask("Disturbing loadframe (the one that makes the big move)", (steps or names)[0], pick)
    disturbed = _ask("Disturbed loadframe (the one that must stay accurate)",
                     next((n for n in sines + names if n != disturber), names[0]), pick)
    if disturbed == disturber:
        raise LabError("loadframe", "the disturbed loadframe must differ from the disturbing one.")

    def scenario(value: str) -> Scenario | None:
        if value.strip() == "step":
            raise LabError("scenario", "'step' is the stepping frame's own rise and settling, with no frame to "
                           "judge; choose baseline or one of the lab's scenarios.")
        return resolve_scenario(lab, value.strip())

    known = ", ".join(["baseline", *(x.name for x in lab.scenarios)])
    sc = _ask(f"Scenario ({known}, or a scenario file)" if lab.scenarios else "Scenario", "baseline", scenario)
    slab = apply_scenario(lab, sc)
    if disturbers_of(slab, disturbed, sc)[:1] != (disturber,):
        # the answer is the scenario's disturber: the frame whose motion the judged frame is measured against
        sc = Scenario(sc.name if sc else "baseline", dict(sc.commands) if sc else {}, (disturber,),
                      sc.t_end if sc else None, sc.description if sc else "")
    target = _ask("Target", f"{disturbed} error < 1 %",
                  lambda v: judgeable(parse_target(v, lab), slab, reference=True))

    def budget(value: str) -> float | None:
        if value.strip().lower() in ("", "none"):
            return None
        try:
            b = float(value.replace("$", "").replace(",", ""))
        except ValueError:
            raise LabError("budget", f"{value!r} is not an amount of dollars (or 'none').") from None
        if b < 0:
            raise LabError("budget", "the budget cannot be negative.")
        return b

    limit = _ask("Budget in $ (or none)", "none", budget)

    def methods(value: str) -> list[str]:
        ms = [m.strip() for m in value.split(",") if m.strip()]
        bad = [m for m in ms if m not in METHODS]
        if not ms or bad:
            raise LabError("methods", f"unknown method(s) {bad or value!r}; choose from {', '.join(METHODS)}.")
        return ms

    ms = _ask("Methods to consider", "close-coupled,rc", methods)

    def where(value: str) -> list[str]:
        out = [pick(v.strip()) for v in value.split(",") if v.strip()]
        if not out:
            raise LabError("loadframes", "name at least one loadframe.")
        return out

    at = _ask("Put filters at", ",".join(names), where)
    drop = _ask("Largest drop across a new orifice at its loadframe's peak flow (or none)", "none",
                lambda v: None if v.strip().lower() == "none" else to_si(v, "Pa", "max drop"))
    click.echo("Screening every catalogue combination, then confirming the best in the nonlinear checker ...")
    res = search(lab, target, load_catalogue(), ms, at, 6, drop, progress=True, scenarios=[sc])
    if limit is not None and res.best is not None and res.best.cost > limit:
        within = [e for e in res.confirmed if e.meets and e.cost <= limit]
        res.best = min(within, key=lambda e: e.cost) if within else None
        res.notes.append(f"budget ${limit:.0f}: " + ("a design fits." if res.best else "no passing design fits."))
    click.echo(result_text(res), nl=False)
    if res.nothing_to_buy:
        return
    if res.best is None:
        click.echo("No design met the target; nothing to write.")
        return
    if click.confirm("Write the design as a lab file?", default=True):
        path = Path(click.prompt("Design file", default="design.toml"))
        if path.exists() and not click.confirm(f"{path} exists. Overwrite it?", default=False):
            click.echo("Kept the existing file; the design was not written.")
        else:
            write_design(lab, res, path, overwrite=True)
            click.echo(f"wrote {path}")
            if click.confirm("Write a report (HTML and PDF)?", default=False):
                out_dir = Path(click.prompt("Report folder", default="report"))
                try:
                    from reports import build_report
                except ImportError:
                    click.echo("The reports package is not available in this installation.")
                    return
                files = build_report(lab, [load_lab(path)], out_dir, overwrite=click.confirm(
                    "Replace an existing report there?", default=False), progress=sys.stderr.isatty())
                click.echo("wrote " + ", ".join(str(p) for p in files.values()))
