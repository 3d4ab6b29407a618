"""Robust design: how likely a candidate is to meet its target over the lab's uncertainty.

A lab's ``[[uncertain]]`` tables say what is not known exactly: a parameter path (as ``calibrate``
names them, :mod:`nonlinear.calibration.paths`) and the range it may lie in::

    [[uncertain]]
    parameter = "fluid.bulk_modulus"            # the oil's effective modulus: air content, temperature
    range = "1.2 GPa .. 1.6 GPa"

    [[uncertain]]
    parameter = "accumulator.*.precharge"       # every accumulator, the bought ones too
    relative = "-20 % .. 0 %"                   # a precharge only drifts down (nitrogen permeates)

``range`` is absolute (units as in the lab file); ``relative`` is a fraction of each component's
own value.  A ``*`` in place of the component's name applies one draw to every component of the
section (a common drift); list components apart for independent ones.  Each parameter is uniform
over its range (what a range says and no more).

:func:`robust_check` runs the nonlinear checker on ``samples`` labs drawn by Latin hypercube
sampling (McKay, Beckman & Conover, *Technometrics* 21, 1979; ``scipy.stats.qmc``) in every
scenario, and gives the fraction that meets the target with its Wilson 95 % interval
(``scipy.stats.binomtest``).  The same draws serve every candidate, so candidates are compared on
common random numbers.
"""

from __future__ import annotations

from collections.abc import Sequence
from concurrent.futures import Executor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from designer.search import Evaluation, confirm, measure_key
from designer.targets import Target
from linhydro.errors import LabError
from linhydro.lab import Lab, Scenario

__all__ = ["Spread", "RobustResult", "parse_spread", "read_spread_file", "draw", "sample_lab", "robust_check",
           "robust_best", "robust_text", "robust_json"]


@dataclass(frozen=True)
class Spread:
    """One uncertain parameter: its path (``*`` for every component of a section) and range.

    Attributes
    ----------
    path : str
        ``section.name.param``, ``section.*.param`` or ``hpu.param`` / ``fluid.param``.
    low, high : float
        The range: SI values (``relative`` False) or fractions of each component's own value
        (``relative`` True: the value is ``x0 * (1 + u)``, u in [low, high]).
    relative : bool
        Whether the range is relative.
    """

    path: str
    low: float
    high: float
    relative: bool = False
    kind: str = ""              # the parameter's display kind ("pressure"...), for the text

    def range_text(self) -> str:
        """The range as a user reads it: per cent, or both unit systems (:func:`linhydro.units.dual`)."""
        from linhydro.units import dual

        if self.relative:
            return f"{100 * self.low:+.0f} % .. {100 * self.high:+.0f} %"
        if self.kind and self.kind != "dimensionless":
            return f"{dual(self.low, self.kind, 3)} .. {dual(self.high, self.kind, 3)}"
        return f"{self.low:.4g} .. {self.high:.4g}"

    def paths(self, lab: Lab) -> list[str]:
        """The concrete parameter paths of this spread in ``lab`` (a ``*`` expanded over its components)."""
        section, comp, name = _split3(self.path)
        if comp != "*":
            return [self.path]
        own = {"accumulator": lab.accumulators, "loadframe": lab.loadframes}
        group = own[section] if section in own else lab.of(section)
        return [f"{section}.{c.name}.{name}" for c in group]

    def values(self, lab: Lab, u: float) -> dict[str, float]:
        """The parameter values for the draw ``u`` in [0, 1] (SI), for every path in ``lab``."""
        from nonlinear.calibration.paths import get_param

        x = self.low + (self.high - self.low) * u
        out = {}
        for p in self.paths(lab):
            out[p] = get_param(lab, p) * (1.0 + x) if self.relative else x
        return out


def _split3(path: str) -> tuple[str, str | None, str]:
    parts = path.split(".")
    if len(parts) == 2:
        return parts[0], None, parts[1]
    if len(parts) == 3:
        return parts[0], parts[1], parts[2]
    raise LabError("uncertain.parameter", f"{path!r} is not a parameter path; write <section>.<name>.<param> "
                   "(e.g. accumulator.acc_lf2.precharge, accumulator.*.precharge) or fluid.<param>.")


def _parse_range(text: Any, unit: str, where: str, relative: bool) -> tuple[float, float]:
    """``"lo .. hi"`` (quantities; percentages for a relative range) -> (lo, hi)."""
    from linhydro.units import to_si

    if not isinstance(text, str) or ".." not in text:
        example = '"-20 % .. 0 %"' if relative else '"1.2 GPa .. 1.6 GPa"'
        raise LabError(where, f"got {text!r}; write the range as \"lo .. hi\", e.g. {example}.")
    lo_s, _, hi_s = text.partition("..")

    def conv(s: str) -> float:
        s = s.strip()
        if relative:
            if s.endswith("%"):
                s = s[:-1].strip()
                try:
                    return float(s) / 100.0
                except ValueError:
                    pass
            else:
                try:
                    return float(s)
                except ValueError:
                    pass
            raise LabError(where, f"got {s!r}; a relative range is in per cent (\"-20 %\") or a fraction.")
        try:
            return float(s)             # a bare number is in the declared SI unit
        except ValueError:
            return to_si(s, unit, where)

    lo, hi = conv(lo_s), conv(hi_s)
    if not lo < hi:
        raise LabError(where, f"got {text!r}; the range's low end must be below its high end.")
    if relative and lo <= -1.0:
        raise LabError(where, f"got {text!r}; a relative range cannot reach -100 % (the value would vanish).")
    return lo, hi


def parse_spread(lab: Lab, doc: dict[str, Any] | None = None, where: str = "uncertain") -> list[Spread]:
    """The lab's ``[[uncertain]]`` tables as spreads (module docstring), each path checked.

    Parameters
    ----------
    lab : Lab
        The lab the paths must exist in.
    doc : dict, optional
        A parsed TOML document whose ``[[uncertain]]`` tables to read instead of the lab's own (a
        spread file, ``design --uncertain FILE``).
    where : str
        How error messages name the tables (the file's path for a spread file).

    Raises
    ------
    LabError
        A table without ``parameter``, with neither or both of ``range`` and ``relative``, a path
        the lab does not have, or a range that is not ``"lo .. hi"`` with lo < hi.
    """
    from nonlinear.calibration.paths import get_param, param_decl

    raw = ((lab.raw or {}) if doc is None else doc).get("uncertain", [])
    raw = [raw] if isinstance(raw, dict) else raw
    out = []
    table = where
    for i, t in enumerate(raw):
        where = f"{table}[{i}]"
        if not isinstance(t, dict) or "parameter" not in t:
            raise LabError(where, "each [[uncertain]] table needs a parameter (a path, e.g. fluid.bulk_modulus).")
        path = str(t["parameter"])
        has_r, has_rel = "range" in t, "relative" in t
        if has_r == has_rel:
            raise LabError(f"{where}.parameter", f"{path}: give either range = \"lo .. hi\" (absolute) or "
                           "relative = \"-20 % .. 0 %\", not both and not neither.")
        section, comp, name = _split3(path)
        probe = path if comp != "*" else f"{section}._.{name}"
        try:
            decl = param_decl(probe)
        except LabError as exc:
            raise LabError(f"{where}.parameter", str(exc).split(": ", 1)[-1]) from None
        sp = Spread(path, *_parse_range(t["relative"] if has_rel else t["range"], decl.unit,
                                        f"{where}.{'relative' if has_rel else 'range'}", has_rel), has_rel,
                    decl.kind)
        paths = sp.paths(lab)
        if comp == "*" and not paths:
            raise LabError(f"{where}.parameter", f"{path}: the lab has no {section} for the * to stand for.")
        for p in paths:
            try:
                get_param(lab, p)
            except LabError as exc:
                raise LabError(f"{where}.parameter", str(exc).split(": ", 1)[-1]) from None
        out.append(sp)
    return out


def read_spread_file(path: str | Path) -> dict[str, Any]:
    """A spread file (``design --uncertain FILE``): ``[[uncertain]]`` tables only, as for a lab."""
    from linhydro.lab import read_tables_file

    return read_tables_file(path, "uncertain", "--uncertain", "spread file")


def draw(spreads: Sequence[Spread], samples: int, seed: int = 0) -> np.ndarray:
    """``samples`` points of the unit hypercube, one column per spread (Latin hypercube)."""
    from scipy.stats import qmc

    if samples < 2:
        raise LabError("--samples", f"got {samples}; a spread needs at least 2 samples.")
    if not spreads:
        raise LabError("--spread", "the lab has no [[uncertain]] tables; say what is uncertain "
                       "(e.g. parameter = \"fluid.bulk_modulus\", range = \"1.2 GPa .. 1.6 GPa\").")
    return qmc.LatinHypercube(d=len(spreads), seed=seed).random(samples)


def sample_lab(lab: Lab, spreads: Sequence[Spread], u: np.ndarray) -> tuple[Lab, dict[str, float]]:
    """``lab`` with every spread's parameter at its draw ``u[k]``, and the values set (SI)."""
    from nonlinear.calibration.paths import with_params

    values: dict[str, float] = {}
    for sp, uk in zip(spreads, u, strict=True):
        values.update(sp.values(lab, float(uk)))
    return with_params(lab, values), values


@dataclass
class RobustResult:
    """One candidate's Monte Carlo: the fraction of draws meeting the target, with its interval."""

    evaluation: Evaluation
    passed: int
    samples: int
    ci95: tuple[float, float]
    measures: list[float] = field(default_factory=list)      # the target's measure in each draw
    worst: dict[str, float] = field(default_factory=dict)    # the draw with the smallest margin

    @property
    def probability(self) -> float:
        """Fraction of the draws that met the target in every scenario."""
        return self.passed / self.samples


def _one(args: tuple) -> tuple[bool, float]:
    lab, target, ref, scenarios = args
    ev = confirm(Evaluation(None, lab, 0.0, {}), target, ref, scenarios)
    return bool(ev.meets), float(ev.nonlinear[measure_key(target)])


def robust_check(candidates: Sequence[Evaluation], target: Target, spreads: Sequence[Spread], samples: int,
                 scenarios: Sequence[Scenario | None] = (None,), base_ripple: dict[str, float] | None = None,
                 seed: int = 0, executor: Executor | None = None, progress: bool = False) -> list[RobustResult]:
    """Each candidate's probability of meeting ``target`` over the spreads (module docstring).

    Parameters
    ----------
    candidates : sequence of Evaluation
        Designs (their ``lab``), typically the nominally confirmed ones; the lab as it stands too.
    target : Target
        What the frame it names must meet, in every scenario.
    spreads : sequence of Spread
        What is uncertain (:func:`parse_spread`).
    samples : int
        Draws per candidate (the same draws for all).
    scenarios : sequence of Scenario or None
        The test program.
    base_ripple : dict, optional
        The reference ripple per scenario for an attenuation target (the nominal lab's).
    seed : int
        Seed of the Latin hypercube.
    executor : Executor, optional
        Where the runs go (default: a process pool over all local cores, as :func:`designer.search.search`).
    progress : bool
        A progress bar on stderr.

    Returns
    -------
    list of RobustResult
        In the order of ``candidates``.
    """
    from tqdm import tqdm

    u = draw(spreads, samples, seed)
    jobs, values = [], []
    for ev in candidates:
        for k in range(samples):
            lab_k, vals = sample_lab(ev.lab, spreads, u[k])
            jobs.append((lab_k, target, base_ripple, list(scenarios)))
            values.append(vals)
    own = executor is None
    if own:
        import os
        from concurrent.futures import ProcessPoolExecutor

        from designer.search import _worker_init

        executor = ProcessPoolExecutor(max_workers=os.cpu_count() or 1, initializer=_worker_init)
    try:
        futs = [executor.submit(_one, j) for j in jobs]
        results = [f.result() for f in tqdm(futs, desc="spread", disable=not progress, unit="run")]
    finally:
        if own:
            executor.shutdown(cancel_futures=True)
    from scipy.stats import binomtest

    out = []
    for i, ev in enumerate(candidates):
        rs = results[i * samples:(i + 1) * samples]
        vs = values[i * samples:(i + 1) * samples]
        passed = sum(ok for ok, _ in rs)
        ci = binomtest(passed, samples).proportion_ci(0.95, method="wilson")
        k_worst = min(range(samples), key=lambda k: target.margin(rs[k][1]))
        out.append(RobustResult(ev, passed, samples, (float(ci.low), float(ci.high)), [m for _, m in rs],
                                {**vs[k_worst], "measure": rs[k_worst][1]}))
    return out


def _label(ev: Evaluation) -> str:
    return ev.design.label() if ev.design is not None else "the lab as it stands"


def robust_text(results: Sequence[RobustResult], target: Target, spreads: Sequence[Spread],
                required: float) -> str:
    """The Monte Carlo table: each candidate's cost, probability and interval, worst draw."""
    from linhydro.units import dual

    if not results:
        return ("Robust check: no candidate meets the target on the nominal lab, so there is nothing to spread; "
                "widen --methods or the catalogue, or --confirm more candidates.\n")
    n = results[0].samples
    lines = [f"Robust check: {n} Latin-hypercube draws of "
             + ", ".join(f"{s.path} {s.range_text()}" for s in spreads)
             + f" (uniform), each in every scenario; required: P(meets '{target.text}') >= {required:.0%} "
             "of the draws (the interval narrows with --samples)"]
    kind = {"error": None, "ripple": "pressure", "attenuation": None}[target.kind]
    for r in results:
        worst = r.worst["measure"]
        w = dual(worst, kind, 3) if kind else f"{worst:.3g}{' %' if target.kind == 'error' else ' dB'}"
        ok = "meets" if r.ci95[0] >= required or r.probability >= required else "falls short"
        lines.append(f"  ${r.evaluation.cost:,.0f}  {_label(r.evaluation)}: P = {r.probability:.0%} "
                     f"({r.passed}/{r.samples}; 95 % {r.ci95[0]:.0%} .. {r.ci95[1]:.0%}), worst draw {w}: {ok}")
    best = robust_best(results, required)
    lines.append(f"  cheapest robust design: {_label(best.evaluation)} (${best.evaluation.cost:,.0f})" if best
                 else f"  no candidate meets the target in {required:.0%} of the draws; widen --methods or "
                      "the catalogue, or --confirm more candidates.")
    return "\n".join(lines) + "\n"


def robust_best(results: Sequence[RobustResult], required: float) -> RobustResult | None:
    """The cheapest candidate whose observed probability is at least ``required``."""
    ok = [r for r in results if r.probability >= required]
    return min(ok, key=lambda r: r.evaluation.cost) if ok else None


def robust_json(results: Sequence[RobustResult], spreads: Sequence[Spread], required: float) -> dict[str, Any]:
    """JSON-ready: the spreads, each candidate's probability, interval and worst draw, the choice."""
    best = robust_best(results, required)
    return {"spreads": [{"parameter": s.path, "low": s.low, "high": s.high, "relative": s.relative}
                        for s in spreads],
            "required_probability": required,
            "candidates": [{"design": _label(r.evaluation), "cost": r.evaluation.cost, "probability": r.probability,
                            "passed": r.passed, "samples": r.samples, "ci95": list(r.ci95), "worst": r.worst,
                            "measures": r.measures} for r in results],
            "best": None if best is None else {"design": _label(best.evaluation), "cost": best.evaluation.cost,
                                               "probability": best.probability}}
