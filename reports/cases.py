"""The labs a report compares (the base lab and each design), each analysed once.

A :class:`Case` holds one lab with its linear network, its linear analysis
(:func:`linhydro.analysis.analyze`) and, when asked, its nonlinear baseline run
(:func:`nonlinear.check.run_check`).  Every section of the report reads these; nothing is
computed twice.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from linhydro.analysis import analyze, to_json_ready
from linhydro.errors import LabError
from linhydro.lab import Lab
from linhydro.network import Network
from nonlinear.check import baseline_roles, run_check
from nonlinear.model import SimResult
from nonlinear.seed_reference import SEED_RESULTS

__all__ = ["Case", "Roles", "prepare_cases", "roles_of", "short_name", "seed_key"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Roles:
    """Which loadframe disturbs which: the disturber steps, the disturbed tracks a sine."""

    disturber: str | None
    disturbed: str | None
    from_scenario: bool


def roles_of(lab: Lab) -> Roles:
    """The baseline scenario's roles, else the first two loadframes, else none."""
    try:
        dist, sine_lf, _, _ = baseline_roles(lab)
        return Roles(dist, sine_lf, True)
    except LabError:
        names = [lf.name for lf in lab.loadframes]
        if len(names) >= 2:
            return Roles(names[0], names[1], False)
        return Roles(None, None, False)


def seed_key(lab: Lab) -> str | None:
    """The key of :data:`nonlinear.seed_reference.SEED_RESULTS` this lab is, if any.

    The built-in examples name themselves in words (``"Seed case 2: RC filter ..."``); their file
    name (``seed_rc_filter``) is the key.  Either may match.
    """
    for cand in (lab.name, Path(lab.source).stem if lab.source else ""):
        if cand in SEED_RESULTS:
            return cand
    return None


def short_name(lab: Lab) -> str:
    """A short label for tables and legends: the file name of the lab, else its name."""
    stem = Path(lab.source).stem if lab.source and lab.source != "<dict>" else ""
    return stem or lab.name


@dataclass
class Case:
    """One lab of the report, analysed.

    Attributes
    ----------
    lab : Lab
        The lab.
    is_base : bool
        True for the lab the designs are compared against.
    network : Network
        Its linear network (distributed lines, gas-law accumulators).
    analysis : dict
        ``to_json_ready(analyze(lab))``.
    check : dict or None
        The report of :func:`nonlinear.check.run_check`, if the nonlinear run was made.
    sim : SimResult or None
        Its time traces.
    check_error : str
        Why there is no nonlinear run (empty if there is one or none was asked).
    timings : dict
        Wall time of each step [s].
    """

    lab: Lab
    is_base: bool
    network: Network
    analysis: dict[str, Any]
    roles: Roles
    check: dict[str, Any] | None = None
    sim: SimResult | None = None
    check_error: str = ""
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def name(self) -> str:
        """Short label (file name of the lab)."""
        return short_name(self.lab)

    @property
    def seed_key(self) -> str | None:
        """Its key in the seed's published results, if it is one of the seed's cases."""
        return seed_key(self.lab)


def _case(lab: Lab, is_base: bool, run_nonlinear: bool) -> Case:
    t0 = time.perf_counter()
    net = Network(lab)
    res = to_json_ready(analyze(lab))
    case = Case(lab=lab, is_base=is_base, network=net, analysis=res, roles=roles_of(lab))
    case.timings["linear"] = time.perf_counter() - t0
    if run_nonlinear:
        t0 = time.perf_counter()
        try:
            check, sim = run_check(lab)
            if check.get("method") == "pre-step":
                case.check, case.sim = check, sim
            else:           # the time-domain sections read the pre-step window (traces, the seed's tables)
                case.check_error = (f"its scenario (no single step before settled sines) is checked against a run "
                                    f"with its disturbers held still, which this report does not show yet; "
                                    f"`linhydro check {lab.source or lab.name}` gives its measures per frame.")
        except LabError as exc:
            case.check_error = str(exc)
        case.timings["nonlinear"] = time.perf_counter() - t0
    else:
        case.check_error = "the time-domain run was not asked for (run_nonlinear=False)."
    log.debug("case %s: %s", case.name, case.timings)
    return case


def prepare_cases(lab: Lab, designs: list[Lab], run_nonlinear: bool, progress: bool = False) -> list[Case]:
    """Analyse the base lab and each design once.

    Parameters
    ----------
    lab : Lab
        The base lab.
    designs : list of Lab
        The designs, in the order the report shows them.
    run_nonlinear : bool
        Also run each lab's baseline scenario in the time domain (``run_check``, rtol 1e-5).
    progress : bool
        Show a progress bar on stderr, one step per lab (its analysis and its run).

    Returns
    -------
    list of Case
        The base lab's case first, then one per design.
    """
    from tqdm import tqdm

    todo = [(lab, True)] + [(d, False) for d in designs]
    what = "analysis and runs" if run_nonlinear else "analysis"
    return [_case(x, is_base, run_nonlinear) for x, is_base in tqdm(todo, desc=f"report: {what}", unit="lab",
                                                                   disable=not progress)]
