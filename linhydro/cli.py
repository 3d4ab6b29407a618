"""The ``linhydro`` command: a thin layer over the API (``linhydro --help``).

Start-up stays light: this module imports click and nothing heavy.  Each command imports what it
needs in its body, and a command that takes a lab reads and checks it first (:func:`_loads_lab`),
so ``--help``, ``--version``, ``examples`` and a wrong lab file never import python-control,
scipy.signal or numba (``tests/test_startup.py`` checks the import graph).
"""

from __future__ import annotations

import functools
import json
import math
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

import click

from linhydro.errors import LabError

if TYPE_CHECKING:
    from linhydro.lab import Lab

__all__ = ["main"]


def _fail(msg: str) -> None:
    click.echo(f"linhydro: error: {msg}", err=True)
    sys.exit(2)


class Quantity(click.ParamType):
    """A command-line quantity in the lab file's vocabulary: ``"500 ms"``, ``"2 kHz"``, or a bare
    number in the SI unit the option names (``--t-end 10`` is 10 s)."""

    name = "quantity"

    def __init__(self, unit: str) -> None:
        self.unit = unit

    def convert(self, value: Any, param: click.Parameter | None, ctx: click.Context | None) -> float:
        if isinstance(value, int | float):
            return float(value)
        try:
            return float(value)
        except ValueError:
            pass
        from linhydro.units import to_si  # pint only when a unit is written

        opt = param.opts[0] if param is not None and param.opts else "value"
        try:
            return to_si(value, self.unit, opt)
        except LabError as exc:
            self.fail(f"{exc.message} Give a number in {self.unit} or a quantity with its unit.", param, ctx)


def _lab(ref: str) -> Lab:
    """The lab ``ref`` names, read once per command (:func:`_loads_lab` may have read it already)."""
    from linhydro.lab import load_lab

    ctx = click.get_current_context(silent=True)
    labs: dict[str, Lab] = ctx.meta.setdefault("linhydro.labs", {}) if ctx is not None else {}
    if ref not in labs:
        labs[ref] = load_lab(ref)
    return labs[ref]


def _loads_lab(command: Callable[..., Any]) -> Callable[..., Any]:
    """Read and check the command's ``lab`` argument before its body imports the models.

    A wrong lab file is then reported at the cost of the lab loader alone, not of python-control,
    scipy.signal and numba, which the commands' bodies import first; the body's own ``_lab(lab)``
    gets the same, already checked, object.
    """
    @functools.wraps(command)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        if isinstance(kwargs.get("lab"), str):
            _lab(kwargs["lab"])
        if command.__name__ in _SIMULATING:
            _say_if_compiling()
        return command(*args, **kwargs)
    return wrapper


#: the commands that run the nonlinear model
_SIMULATING = {"check", "design", "synth", "calibrate", "report"}


def _say_if_compiling() -> None:
    """Tell the user before numba compiles the simulator (once after an install: about a minute)."""
    from nonlinear.kernel import compiled_and_cached

    if not compiled_and_cached():
        click.echo("linhydro: compiling the simulator for this machine: once after an install or an "
                   "update, about a minute ...", err=True)


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="linhydro")
def cli() -> None:
    """Hydraulic crosstalk analysis for multi-loadframe labs.

    LAB is a lab file (TOML) or a built-in example's name (see `linhydro examples`).
    """


@cli.command()
def examples() -> None:
    """List the built-in example labs."""
    import tomllib

    from linhydro.lab import example_path, list_examples

    for name in list_examples():
        # the description only: building every example's components needs pint (about 1 s)
        doc = tomllib.loads(example_path(name).read_text(encoding="utf-8"))
        meta = doc.get("lab", {})
        click.echo(f"{name:<28} {meta.get('description', '') if isinstance(meta, dict) else ''}")


@cli.command()
@click.argument("lab")
@click.option("--json", "as_json", is_flag=True, help="Print JSON (SI units) instead of tables.")
@click.option("--seed-capacitance", is_flag=True,
              help="Accumulators as C = V/beta (the seed's Eq. 3.2.4) instead of the gas law.")
@click.option("--model", type=click.Choice(["distributed", "lumped"]), default="distributed",
              show_default=True, help="Line model for frequency responses.")
@_loads_lab
def analyze(lab: str, as_json: bool, seed_capacitance: bool, model: str) -> None:
    """Linear analysis: R and C of each part, filter cutoffs, crosstalk, resonances, margins."""
    from linhydro.analysis import analyze as run
    from linhydro.analysis import format_text, to_json_ready

    res = run(_lab(lab), seed_capacitance=seed_capacitance, model=model)
    if as_json:
        click.echo(json.dumps(to_json_ready(res), indent=2))
    else:
        click.echo(format_text(res), nl=False)


@cli.command()
@click.argument("lab")
@click.option("--from", "src", required=True, help="Input, e.g. lf1.command, lf2.demand, lf2.flow.")
@click.option("--to", "dst", required=True, help="Output, e.g. lf2.error, hpu.pressure.")
@click.option("-o", "--output", "out", required=True, type=click.Path(dir_okay=False),
              help="Image file (.png or .svg).")
@click.option("--overwrite", is_flag=True, help="Replace OUTPUT if it exists.")
@click.option("--seed-capacitance", is_flag=True, help="Accumulators as C = V/beta.")
@_loads_lab
def bode(lab: str, src: str, dst: str, out: str, overwrite: bool, seed_capacitance: bool) -> None:
    """Bode plot of one path through the lab, filter cutoffs marked."""
    from linhydro.filters import analyse_filter, find_filters
    from linhydro.network import Network
    from linhydro.plotting import bode_figure

    path = Path(out)
    if path.suffix.lower() not in (".png", ".svg"):
        _fail(f"--output {out!r}: the file must end in .png or .svg.")
    if path.exists() and not overwrite:
        _fail(f"--output {out!r} exists; pass --overwrite to replace it.")
    if not path.parent.exists():
        _fail(f"--output {out!r}: the folder {str(path.parent)!r} does not exist.")
    the_lab = _lab(lab)
    net = Network(the_lab, seed_capacitance=seed_capacitance)
    net.response([1.0], [src], [dst])  # checks the names with a clear message
    cut = []
    for flt in find_filters(the_lab):
        r = analyse_filter(net, flt, None)
        key = "isolated_seed" if seed_capacitance else "isolated_gas"
        if key in r:
            cut.append((f"{flt.loadframe} {flt.kind} -3 dB", r[key]["cutoff_3db_hz"]))
    a = the_lab.analysis
    bode_figure(net, src, dst, path, cut, a.min_frequency, a.max_frequency)
    click.echo(f"wrote {path}")


@cli.command()
@click.argument("lab")
@click.option("--scenario", default="baseline", show_default=True,
              help="baseline: the lab's own commands; step: rise and settling of the stepping loadframe "
                   "(seed 2.2.2.4.4); NAME: one of the lab's [[scenario]] tables; FILE: a TOML file holding "
                   "one [[scenario]] table.")
@click.option("--json", "as_json", is_flag=True, help="Print JSON (SI units).")
@click.option("--t-end", type=Quantity("s"), default=None,
              help="Simulated time, e.g. \"8 s\" or 8 (default: the scenario's t_end, else the step + 5 s "
                   "in the seed's step-and-sines scenario, else long enough for every command).")
@click.option("--rtol", type=float, default=1e-5, show_default=True, help="Relative tolerance.")
@click.option("--target", "target_text", default=None,
              help='The judged loadframe and what it must meet, as for `design`: "frameC error < 1 %", '
                   '"lf2 ripple < 10 psi"; a bare number N means "<first judged frame> error < N %" '
                   '(default 1).  Every sine or profile frame\'s measures are reported.')
@click.option("--traces", type=click.Path(dir_okay=False), default=None, help="Save time traces (CSV).")
@click.option("--plot", type=click.Path(dir_okay=False), default=None, help="Save a plot of the traces (png/svg).")
@click.option("--overwrite", is_flag=True, help="Replace existing output files.")
@_loads_lab
def check(lab: str, scenario: str, as_json: bool, t_end: float | None, rtol: float, target_text: str | None,
          traces: str | None, plot: str | None, overwrite: bool) -> None:
    """Nonlinear time-domain check of one scenario: every precise frame's crosstalk measures, pass/fail."""
    from designer.targets import judge, judgeable, parse_target
    from nonlinear.check import apply_scenario, default_judged, resolve_scenario, run_check, write_traces

    for opt, val in (("--traces", traces), ("--plot", plot)):
        if val and Path(val).exists() and not overwrite:
            _fail(f"{opt} {val!r} exists; pass --overwrite to replace it.")
    the_lab = _lab(lab)
    if scenario == "step":
        from nonlinear.check import run_step

        report, sim = run_step(the_lab, t_end=t_end, rtol=rtol)
        if traces:
            write_traces(sim, Path(traces), overwrite=True)
        if as_json:
            click.echo(json.dumps(report, indent=2))
        else:
            fmt = lambda x: "never" if x is None else f"{x:.3g} s"  # noqa: E731
            click.echo(f"linhydro check: {report['lab']} (step of {report['loadframe']}, "
                       f"{report['amplitude'] * 1e3:g} mm at {report['step_time']:g} s)")
            for w in report["warnings"]:
                click.echo(f"  ! {w}")
            click.echo(f"  rise (10-90 %) {fmt(report['rise_time'])} (seed 0.11 s), 2 % settling "
                       f"{fmt(report['settling_time'])} (seed 0.13 s)")
        return
    sc = resolve_scenario(the_lab, scenario)
    slab = apply_scenario(the_lab, sc)
    target = parse_target(target_text or "1", the_lab, default_loadframe=default_judged(slab, sc))
    judgeable(target, slab, reference=False)
    report, sim = run_check(the_lab, t_end=t_end, rtol=rtol, judged=None if target.every else target.loadframe,
                            scenario=sc)
    judge(target, report)
    if traces:
        write_traces(sim, Path(traces), overwrite=True)
    if plot:
        from nonlinear.plots import plot_traces

        plot_traces(sim, Path(plot), report)
    if as_json:
        from linhydro.analysis import to_json_ready

        click.echo(json.dumps(to_json_ready(report), indent=2, default=float))
    else:
        from nonlinear.plots import format_check

        click.echo(format_check(report), nl=False)
    if not report["pass"]:
        sys.exit(1)


@cli.command()
@click.argument("lab")
@click.option("--target", "target_text", required=True,
              help='e.g. "lf2 error < 1 %", "lf2 ripple < 10 psi", "lf2 attenuation >= 20 dB at 20 Hz".')
@click.option("--methods", default="close-coupled,rc", show_default=True,
              help="Comma-separated: close-coupled, rc, rc2 (two independently sized stages), rc3, compensation "
                   "(supply-pressure compensation in the controller), compensation+rc, compensation+close-coupled, "
                   "feedforward (the command feed-forward of another frame's supply dip, $0), feedforward+rc.")
@click.option("--at", "at_lfs", default=None, help="Comma-separated loadframes to filter (default: all).")
@click.option("--catalog", "catalog", default=None, type=click.Path(dir_okay=False),
              help="Your parts catalogue (TOML); default: the built-in one from the seed's prices.")
@click.option("--max-drop", default=None,
              help='Largest steady drop a new orifice may take at its loadframe\'s peak flow (the '
                   '"drop @ peak flow" column), e.g. "300 psi".')
@click.option("--confirm", "n_confirm", default=6, show_default=True, type=int,
              help="Nonlinear confirmations at most.")
@click.option("--scheduler", default=None, help="Dask scheduler address for the nonlinear runs.")
@click.option("--scenario", "scenario_refs", multiple=True,
              help="A scenario the target must hold in, as for `check` (baseline, a [[scenario]] of the lab, "
                   "or a scenario file); repeat for a test program of several (default: baseline).")
@click.option("--spread", is_flag=True,
              help="Robust design: confirm the candidates over the lab's [[uncertain]] ranges by Monte Carlo "
                   "and pick the cheapest that meets the target with --probability.")
@click.option("--uncertain", "uncertain_file", default=None, type=click.Path(dir_okay=False),
              help="A TOML file of [[uncertain]] tables to spread instead of the lab's own (--spread).")
@click.option("--samples", default=16, show_default=True, type=int, help="Monte Carlo draws per candidate (--spread).")
@click.option("--probability", "required", default=0.9, show_default=True, type=float,
              help="Fraction of the draws a robust design must meet the target in (--spread).")
@click.option("--seed", default=0, show_default=True, type=int, help="Seed of the draws (--spread).")
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
@click.option("-o", "--output", "out", default=None, type=click.Path(dir_okay=False),
              help="Write the chosen design as a lab file.")
@click.option("--overwrite", is_flag=True, help="Replace OUTPUT if it exists.")
@_loads_lab
def design(lab: str, target_text: str, methods: str, at_lfs: str | None, catalog: str | None,
           max_drop: str | None, n_confirm: int, scheduler: str | None, scenario_refs: tuple[str, ...],
           spread: bool, uncertain_file: str | None, samples: int, required: float, seed: int,
           as_json: bool, out: str | None, overwrite: bool) -> None:
    """Size crosstalk filters: screen the catalogue linearly, confirm nonlinearly, pick the cheapest."""
    from designer.catalogue import load_catalogue
    from designer.output import result_json, result_text, write_design
    from designer.search import search
    from designer.targets import parse_target
    from linhydro.analysis import to_json_ready
    from linhydro.units import to_si
    from nonlinear.check import resolve_scenario

    if out and Path(out).exists() and not overwrite:
        _fail(f"--output {out!r} exists; pass --overwrite to replace it.")
    if out and not Path(out).resolve().parent.is_dir():
        _fail(f"--output {out!r}: the folder {str(Path(out).resolve().parent)!r} does not exist.")
    if uncertain_file and not spread:
        _fail("--uncertain names what --spread draws from; pass --spread too.")
    the_lab = _lab(lab)
    target = parse_target(target_text, the_lab)
    if "step" in scenario_refs:
        _fail("--scenario step is the stepping frame's own rise and settling, with no frame to judge; "
              "design for baseline or a named scenario.")
    scenarios = [resolve_scenario(the_lab, ref) for ref in dict.fromkeys(scenario_refs or ("baseline",))]
    cat = load_catalogue(catalog)
    drop = to_si(max_drop, "Pa", "--max-drop") if max_drop else None
    spreads = None
    if spread:
        from designer.robust import draw, parse_spread, read_spread_file

        if not 0.0 < required <= 1.0:
            _fail(f"--probability {required:g}: expected a fraction in (0, 1], e.g. 0.9.")
        doc = None
        if uncertain_file:
            doc = read_spread_file(uncertain_file)
        spreads = parse_spread(the_lab, doc, f"{uncertain_file}: uncertain" if uncertain_file else "uncertain")
        draw(spreads, samples)             # checks --samples and that there is a spread before any run
    executor = None
    client = None
    if scheduler:
        try:
            from distributed import Client
        except ImportError:
            _fail("--scheduler needs Dask: pip install 'distributed'.")
        try:
            client = Client(scheduler, timeout=10)
        except OSError as exc:
            _fail(f"--scheduler {scheduler!r}: cannot reach the Dask scheduler ({exc}).")
        executor = client.get_executor()
    try:
        res = search(the_lab, target, cat, [m.strip() for m in methods.split(",") if m.strip()],
                     [x.strip() for x in at_lfs.split(",")] if at_lfs else None, n_confirm, drop, executor,
                     progress=not as_json and sys.stderr.isatty(), scenarios=scenarios,
                     always_screen=spread)
        robust = None
        if spreads is not None and not res.interrupted:
            from designer.robust import robust_best, robust_check

            # the nominally passing: the lab as it stands when it does, and every confirmed design that does
            cands = sorted((e for e in [res.base, *res.confirmed] if e.meets), key=lambda e: e.cost)
            ref = {n: x["ripple_amplitude"] for n, x in res.base.nonlinear["scenarios"].items()}
            robust = robust_check(cands, target, spreads, samples, scenarios, ref, seed, executor,
                                  progress=not as_json and sys.stderr.isatty())
            best = robust_best(robust, required)
            res.best = None if best is None or best.evaluation is res.base else best.evaluation
    finally:
        if client is not None:
            client.close()
    robust_nothing = robust is not None and res.best is None and robust_best(robust, required) is not None
    if out and res.best is not None:
        write_design(the_lab, res, Path(out), overwrite=True)
    if as_json:
        doc = result_json(res)
        if robust is not None:
            from designer.robust import robust_json

            doc["robust"] = robust_json(robust, spreads, required)
        click.echo(json.dumps(to_json_ready(doc), indent=2))
    else:
        click.echo(result_text(res), nl=False)
        if robust is not None:
            from designer.robust import robust_text

            click.echo(robust_text(robust, target, spreads, required), nl=False)
        if out and res.best is not None:
            click.echo(f"wrote {out}")
        elif out and res.nothing_to_buy:
            click.echo(f"nothing to buy, so no design file written ({out})")
    if robust is not None:
        if res.best is None and not robust_nothing:
            sys.exit(1)
    elif res.best is None and not res.nothing_to_buy:
        sys.exit(1)


@cli.command()
def wizard() -> None:
    """Answer a few questions; get a sized, confirmed, costed filter (and its lab file)."""
    from designer.wizard import run_wizard

    run_wizard()


@cli.command()
@click.argument("lab")
@click.option("--hidden", multiple=True,
              help='A parameter the data differ in, e.g. "loadframe.lf2.viscous_friction=6000" '
                   "(SI number or a quantity with unit); repeat for more.")
@click.option("--signals", default="hpu.pressure,lf2.pressure,lf2.position,lf2.command", show_default=True,
              help="Comma-separated signals to record.")
@click.option("--t-end", type=Quantity("s"), default=2.0, show_default=True,
              help='Recorded time, e.g. "2 s" or 2.')
@click.option("--rate", type=Quantity("Hz"), default=500.0, show_default=True,
              help='Sample rate, e.g. "2 kHz" or 500.')
@click.option("--seed", type=int, default=0, show_default=True, help="Noise seed.")
@click.option("-o", "--output", "out", required=True, type=click.Path(dir_okay=False), help="CSV file to write.")
@click.option("--overwrite", is_flag=True, help="Replace OUTPUT if it exists.")
@_loads_lab
def synth(lab: str, hidden: tuple[str, ...], signals: str, t_end: float, rate: float, seed: int, out: str,
          overwrite: bool) -> None:
    """Write synthetic "measured" data: the model with hidden changes, seen through real sensors."""
    from linhydro.units import to_si
    from nonlinear.calibration.paths import param_decl
    from nonlinear.calibration.synth import synthesize, write_csv

    if Path(out).exists() and not overwrite:
        _fail(f"--output {out!r} exists; pass --overwrite to replace it.")
    if not Path(out).resolve().parent.is_dir():
        _fail(f"--output {out!r}: the folder {str(Path(out).parent)!r} does not exist; create it first.")
    for opt, v in (("--rate", rate), ("--t-end", t_end)):
        if not (math.isfinite(v) and v > 0):
            _fail(f"{opt} {v:g}: expected a positive number.")
    names = [x.strip() for x in signals.split(",") if x.strip()]
    if not names:
        _fail(f"--signals {signals!r}: name at least one signal to record, e.g. hpu.pressure,lf2.position.")
    the_lab = _lab(lab)
    values = {}
    for h in hidden:
        path, _, val = h.partition("=")
        if not val:
            _fail(f"--hidden {h!r}: write path=value, e.g. loadframe.lf2.viscous_friction=6000.")
        try:
            decl = param_decl(path.strip())
        except LabError as exc:
            _fail(f"--hidden: {exc.message}")
        try:
            values[path.strip()] = float(val)        # a bare number: SI, as --help says
        except ValueError:
            values[path.strip()] = to_si(val.strip(), decl.unit, f"--hidden {path}")
    m = synthesize(the_lab, values, names, t_end, rate, seed=seed)
    write_csv(m, Path(out), overwrite=True)
    click.echo(f"wrote {out}: {m.t.size} samples of {', '.join(m.signals)}")


@cli.command()
@click.option("--lab", "lab", required=True, help="Lab file or built-in example.")
@click.option("--data", "data", required=True, multiple=True, type=click.Path(dir_okay=False),
              help="Measured data: CSV, .mat, or a data description (.toml); repeat to fit several records "
                   "at once (with --condition).")
@click.option("--condition", "conditions", multiple=True,
              help='A parameter as each record was taken, one value per --data in order: e.g. '
                   '"accumulator.acc.precharge=130 bar, 115 bar" (the records\' labels); repeat.')
@click.option("--fit", "fits", multiple=True,
              help='A parameter to fit: path or path=lo..hi, e.g. "loadframe.lf2.viscous_friction"; repeat '
                   "(default: the lab file's [[uncertain]] entries).")
@click.option("--no-fit", "no_fit", is_flag=True,
              help="Fit nothing: take the lab's model as it stands (a calibrated lab) to the residual and trace.")
@click.option("--weighting", type=click.Choice(["spread", "noise"]), default="spread", show_default=True,
              help="Scale each signal's residual by its spread, or by its measurement noise (weighted least squares).")
@click.option("--sensors", "sensors", is_flag=True,
              help="Let the trace also consider the transducers: a lag or a delay of each measured signal.")
@click.option("--trace/--no-trace", "do_trace", default=True, show_default=True,
              help="After the fit, search the effect library for what the residual still carries.")
@click.option("--json", "as_json", is_flag=True, help="Print JSON.")
@click.option("-o", "--output", "out_dir", default=None, type=click.Path(file_okay=False),
              help="Folder for the fitted lab file and the report JSON.")
@click.option("--report", "report_formats", default=None, is_flag=False, flag_value="html,pdf",
              metavar="[html,pdf]",
              help="Also write the report calibration.html and/or calibration.pdf into the -o folder: errors "
                   "before and after, the effects found, the residuals' evidence (--report alone: both).")
@click.option("--overwrite", is_flag=True, help="Replace files in the output folder.")
@_loads_lab
def calibrate(lab: str, data: tuple[str, ...], conditions: tuple[str, ...], fits: tuple[str, ...], no_fit: bool,
              weighting: str, sensors: bool, do_trace: bool, as_json: bool, out_dir: str | None,
              report_formats: str | None, overwrite: bool) -> None:
    """Fit the lab to measured data, trace what the residual still carries to the effects the model
    lacks, and report the error before and after.

    With several --data, the parameters are fitted to every record at once, each simulated at its
    --condition (the rig's known state when it was recorded); the effect loop then runs on each
    record by itself (calibrate --no-fit from the fitted lab)."""
    from nonlinear.calibration.data import read_measurements
    from nonlinear.calibration.records import parse_conditions
    from nonlinear.calibration.session import (
        calibration_text,
        fit_specs,
        output_files,
        run_calibration,
        write_calibration,
    )

    report_files: dict[str, Path] = {}
    if report_formats is not None:
        if not out_dir:
            _fail("--report needs a folder to write to: add -o DIR.")
        from reports.calibration import planned_files
        from reports.pdf import check_available

        report_files = planned_files(Path(out_dir), report_formats.split(","))
        if "pdf" in report_files:
            check_available()
    the_lab = _lab(lab)
    per_record = parse_conditions(conditions, len(data))
    if len(data) > 1 and report_formats is not None:
        _fail("--report takes one record; give one --data (calibrate --no-fit --report on each record "
              "from the fitted lab).")
    if len(data) > 1 and no_fit:
        _fail("--no-fit takes one record: the loop traces one record at a time; give one --data.")
    if len(data) == 1 and per_record[0]:
        from nonlinear.calibration.paths import with_params

        try:
            the_lab = with_params(the_lab, per_record[0])      # the lab as this record was taken
        except LabError as exc:
            _fail(f"--condition: {exc.message}")
    metas = [read_measurements(d, the_lab) for d in data]
    meas = metas[0]
    specs = fit_specs(the_lab, fits, no_fit)
    if out_dir:
        d = Path(out_dir)
        if d.exists() and not d.is_dir():
            _fail(f"-o {out_dir!r} exists and is not a folder.")
        existing = [str(p) for p in output_files(d, report_files) if p.exists()]
        if existing and not overwrite:
            _fail(f"{', '.join(existing)} exist{'s' if len(existing) == 1 else ''}; refusing to overwrite "
                  f"(pass --overwrite to replace {'it' if len(existing) == 1 else 'them'}).")
    if len(data) > 1:
        from nonlinear.calibration.records import Record
        from nonlinear.calibration.session import run_records

        run = run_records(the_lab, [Record(m, d, c) for m, d, c in zip(metas, data, per_record, strict=True)],
                          specs, weighting=weighting)
    else:
        run = run_calibration(the_lab, meas, specs, data[0], weighting=weighting, sensors=sensors, trace=do_trace,
                              progress=not as_json and sys.stderr.isatty())
    written = write_calibration(run, meas, d, tuple(report_files), overwrite) if out_dir else []
    if as_json:
        click.echo(json.dumps(run.report, indent=2))
        if written:
            click.echo(f"wrote {', '.join(str(p) for p in written)}", err=True)
    else:
        click.echo(calibration_text(run, meas))
        for p in written:
            click.echo(f"wrote {p}")


@cli.command()
@click.argument("lab")
@click.option("--design", "designs", multiple=True, help="A design lab file (or example) to compare; repeat.")
@click.option("--format", "formats", default="html,pdf", show_default=True, help="html, pdf or both.")
@click.option("-o", "--output", "out_dir", required=True, type=click.Path(file_okay=False), help="Report folder.")
@click.option("--overwrite", is_flag=True, help="Replace an existing report in the folder.")
@click.option("--linear-only", is_flag=True, help="Skip the nonlinear runs (faster, no time traces).")
@_loads_lab
def report(lab: str, designs: tuple[str, ...], formats: str, out_dir: str, overwrite: bool, linear_only: bool) -> None:
    """A report for a lab manager: parameters, Bode plots, time traces, seed tables, costs, audit."""
    from reports import build_report

    fmts = tuple(f.strip() for f in formats.split(",") if f.strip())
    files = build_report(_lab(lab), [_lab(d) for d in designs], Path(out_dir), formats=fmts, overwrite=overwrite,
                         run_nonlinear=not linear_only, progress=sys.stderr.isatty())   # bars on a terminal only
    for p in files.values():
        click.echo(f"wrote {p}")


def _fresh_dir(base: Path) -> Path:
    """``base``, or ``base-2``, ``base-3`` ... the first that does not exist yet (nothing is overwritten)."""
    if not base.exists():
        return base
    k = 2
    while Path(f"{base}-{k}").exists():
        k += 1
    return Path(f"{base}-{k}")


@cli.command()
@click.option("-o", "--output", "out_dir", default="linhydro-demo", show_default=True,
              type=click.Path(file_okay=False), help="Folder for the demo's files (a new one if it exists).")
def demo(out_dir: str) -> None:
    """The whole chain on the seed's lab: analysis, design, nonlinear confirmation, report."""
    _say_if_compiling()
    from designer.catalogue import load_catalogue
    from designer.output import result_text, write_design
    from designer.search import search
    from designer.targets import parse_target
    from linhydro.analysis import analyze as run_analysis
    from linhydro.lab import load_lab

    d = _fresh_dir(Path(out_dir))
    if str(d) != out_dir:
        click.echo(f"{out_dir} exists; writing to {d} instead (nothing is overwritten).")
    d.mkdir(parents=True)
    lab = load_lab("seed_baseline")
    click.echo("1/4 linear analysis of the seed's baseline lab (linhydro analyze seed_baseline)")
    res = run_analysis(lab)
    for w in res["warnings"]:
        click.echo(f"    ! {w}")
    ct = res["crosstalk"]
    for r in ct["ripple"][:1]:
        click.echo(f"    LF2's {r['frequency_hz']:g} Hz ripple at LF2, predicted: "
                   f"{r['pressure_amplitude'][lab.loadframe('lf2').ports[0]] / 6894.757:.0f} psi by the linear "
                   "model; the time-domain runs below agree within 1 dB, both models taking steady line "
                   "friction by default (README, 'Physics')")
    click.echo("2/4 filter design: target 'lf2 error < 1 %' (linhydro design ... --methods close-coupled,rc)")
    result = search(lab, parse_target("lf2 error < 1 %", lab), load_catalogue(), ("close-coupled", "rc"),
                    max_confirm=4, progress=sys.stderr.isatty())
    click.echo(result_text(result), nl=False)
    if result.best is None:
        _fail("no design met the target.")
    design_file = write_design(lab, result, d / "design.toml")
    click.echo(f"3/4 the chosen design, confirmed by the nonlinear checker, is {design_file}")
    click.echo("4/4 report (linhydro report seed_baseline --design design.toml --design seed_rc_filter)")
    from reports import build_report

    files = build_report(lab, [load_lab(design_file), load_lab("seed_rc_filter")], d, progress=sys.stderr.isatty())
    for p in files.values():
        click.echo(f"    wrote {p}")
    click.echo(f"Done. Open {files.get('html', next(iter(files.values())))} in a browser.")


#: seconds a command has after Ctrl-C to end by itself (``design`` prints what it has found) before
#: main() ends it: a safety net for an interrupt that is lost or a clean-up that hangs
GRACE = 3.0


class _Interrupt:
    """Ctrl-C as main() sees it: whether it came, and which process is the command's own."""

    received = False
    pid = 0
    raising_again = False            # a dropped KeyboardInterrupt is about to be raised again


def _end_interrupted() -> NoReturn:
    """Say so and end with 130 at once.

    ``os._exit``, not ``sys.exit``: Python's own finalisation takes a further 0.3 s with numba
    loaded, and when the Ctrl-C landed in code run by ``exec`` (dataclasses, numpy's and scipy's
    imports do that) CPython ends the process by SIGINT instead of this exit code (its flag for an
    unhandled KeyboardInterrupt, bpo-1054041, stays set although main() handled it).
    """
    import os

    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):
            pass
    os.write(2, b"linhydro: interrupted\n")
    os._exit(130)


def _end_after_grace() -> None:
    import time

    time.sleep(GRACE)
    _end_interrupted()


def _on_sigint(signum: int, frame: object) -> None:
    """SIGINT: note it and raise KeyboardInterrupt, as Python's own handler does.

    A terminal sends Ctrl-C to every process of the command, process-pool workers too; a worker
    forked from the command ends at once and quietly (its traceback would only bury the answer,
    and its task would hold the command's end back): the command itself reports.  The first
    Ctrl-C also starts the :data:`GRACE` timer (a bare thread: the handler may run while the
    threading module holds its own locks).
    """
    import _thread
    import os

    if os.getpid() != _Interrupt.pid:
        os._exit(130)
    if not _Interrupt.received:
        _Interrupt.received = True
        _thread.start_new_thread(_end_after_grace, ())
    raise KeyboardInterrupt


def _interrupt_main_soon() -> None:
    import _thread
    import signal
    import time

    time.sleep(0.01)                 # the main thread is back in the code the callback interrupted
    _Interrupt.raising_again = False
    _thread.interrupt_main(signal.SIGINT)


def _raise_again_in_main() -> None:
    """Raise a dropped KeyboardInterrupt again in the main thread, from another thread (raised in
    the hook that saw it dropped, it would be dropped again); once, however many hooks saw it."""
    import _thread

    if not _Interrupt.raising_again:
        _Interrupt.raising_again = True
        _thread.start_new_thread(_interrupt_main_soon, ())


def _on_unraisable(info: Any) -> None:
    """A KeyboardInterrupt Python had to drop (raised in a weakref callback or ``__del__``, e.g.
    importlib's module-lock clean-up during start-up): not shown; raised again in the main thread."""
    if isinstance(info.exc_value, KeyboardInterrupt) and _Interrupt.received:
        _raise_again_in_main()
        return
    sys.__unraisablehook__(info)


def _on_uncaught(exc_type: type[BaseException], exc: BaseException, tb: Any) -> None:
    """``sys.excepthook``: a KeyboardInterrupt from a Ctrl-C that C code printed and went on from
    (``PyErr_Print``: Cython's handler of an error it cannot pass on prints the whole traceback so,
    then reports it as unraisable too): not shown; raised again in the main thread.  Anything else
    is printed as Python prints it."""
    if issubclass(exc_type, KeyboardInterrupt) and _Interrupt.received:
        _raise_again_in_main()
        return
    sys.__excepthook__(exc_type, exc, tb)


def _catch_interrupts() -> None:
    """Install :func:`_on_sigint` unless SIGINT is ignored (a background job) or handled otherwise."""
    import os
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        _Interrupt.pid = os.getpid()
        _Interrupt.received = False
        _Interrupt.raising_again = False
        signal.signal(signal.SIGINT, _on_sigint)
        sys.unraisablehook = _on_unraisable
        sys.excepthook = _on_uncaught


def _from_ctrl_c(exc: BaseException) -> bool:
    """Whether ``exc`` stands for a Ctrl-C: one came, or it was raised while handling one."""
    seen: set[int] = set()
    e: BaseException | None = exc
    while e is not None and id(e) not in seen:
        if isinstance(e, KeyboardInterrupt):
            return True
        seen.add(id(e))
        e = e.__cause__ or e.__context__
    return _Interrupt.received


def _dispatch() -> None:
    """Run the command line; bad input ends with one sentence and exit code 2, never a traceback."""
    from threadpoolctl import threadpool_limits

    try:
        with threadpool_limits(limits=1):
            cli.main(standalone_mode=False)
    except click.exceptions.Abort as exc:  # click turns Ctrl-C, and the end of input at a prompt, into Abort
        if _from_ctrl_c(exc):
            raise KeyboardInterrupt from None
        _fail("no answer: the input ended.")
    except LabError as exc:
        _fail(str(exc))
    except RuntimeError as exc:         # e.g. the PDF renderer's system library is missing
        if _from_ctrl_c(exc):           # e.g. a process pool whose workers Ctrl-C ended
            raise KeyboardInterrupt from None
        _fail(str(exc))
    except click.ClickException as exc:
        exc.show()
        sys.exit(exc.exit_code)
    except click.exceptions.Exit as exc:
        sys.exit(exc.exit_code)


def main() -> None:
    """Entry point: bad input ends with one sentence and exit code 2, never a traceback; Ctrl-C with
    "linhydro: interrupted" and exit code 130 (128 + SIGINT, as a shell reports it).

    A command may catch the KeyboardInterrupt to keep and print what it has done so far (``design``
    does); it still ends with exit code 130, so a script can tell an interrupted run from a failed one.
    """
    import os

    # small dense systems: one BLAS thread (several spin against each other on a busy machine).
    # numpy and scipy are imported later, by the command that needs them: their BLAS reads these
    # when it loads; threadpool_limits covers one loaded already (main() called from Python).
    for var in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    _catch_interrupts()
    try:
        _dispatch()
    except KeyboardInterrupt:
        pass
    except SystemExit:
        if not _Interrupt.received:
            raise
    else:
        if not _Interrupt.received:
            return
    _end_interrupted()


if __name__ == "__main__":
    main()
