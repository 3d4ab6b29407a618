"""Crosstalk filters at a loadframe: close-coupled accumulators, RC and N-stage RC ladders.

A filter is found from the lab's topology: walking from a loadframe's supply node towards the
pump, each orifice followed by a node carrying accumulators is one R-C stage; the walk stops at
the first line.  An accumulator on the loadframe's node with no orifice before it is
close-coupled accumulation.

For each filter this module gives

* the isolated ladder ``H(s) = p_out / p_in`` (ideal pressure source at the tap, open output --
  the assumption behind the seed's Eqs. 3.2.2, 3.2.5 and 3.2.6), its exact -3 dB frequency and
  roll-off, beside the seed's formulas;
* the insertion loss in the whole lab: how much less of the loadframe's flow ripple reaches the
  hardline tap (``|Z_tap,lf|`` with the filter against the lab with it removed) at the ripple
  frequency.

For one stage ``H = 1/(1 + sRC)``: the -3 dB frequency is exactly ``1/(2 pi R C)`` (Eq. 3.2.2).
For two stages ``H = 1/(s^2 R1 C1 R2 C2 + s (R1 C1 + R2 C2 + R1 C2) + 1)``: Eq. 3.2.6,
``1/(2 pi sqrt(R1 R2 C1 C2))``, is the natural frequency, not the -3 dB frequency, which for equal
stages lies at ``0.374/(2 pi R C)`` (the loading of stage 1 by stage 2 is the ``R1 C2`` term):
with ``x = w R C``, ``|H|^2 = 1/((1 - x^2)^2 + 9 x^2) = 1/2`` gives ``x^4 + 7 x^2 - 1 = 0``,
``x = sqrt((sqrt(53) - 7)/2) = 0.3742``, so Eq. 3.2.6 is ``1/0.3742 = 2.672`` times the -3 dB
point (:func:`second_order_cutoffs`).  Eq. 3.2.2 applied to the ladder's total R and C,
``1/(2 pi (R1 + R2)(C1 + C2))``, is 0.25/(2 pi R C) for equal stages, 0.668 times the -3 dB point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import brentq

from linhydro.components import Accumulator, LinearContext, Orifice
from linhydro.lab import Lab
from linhydro.network import Network
from linhydro.operating import tree

__all__ = ["Stage", "Filter", "find_filters", "ladder_response", "cutoff_3db", "rolloff",
           "second_order_cutoffs", "analyse_filter", "without_filter", "CUTOFF_MEANING"]

#: what each cutoff key of :func:`analyse_filter` is (printed by ``analyze``, kept in its JSON)
CUTOFF_MEANING = {
    "cutoff_3db_hz": "exact -3 dB frequency of the isolated ladder (pressure source at the tap, output "
                     "open): where the filter passes 1/sqrt(2) of the line's pressure ripple",
    "seed_eq_3_2_2_hz": "seed Eq. 3.2.2, 1/(2 pi R C), with the ladder's total R and total C; exact -3 dB "
                        "for one stage, an estimate for more",
    "seed_eq_3_2_6_hz": "seed Eq. 3.2.6, 1/(2 pi sqrt(R1 R2 C1 C2)): the 2-stage ladder's natural "
                        "frequency (undamped), not a -3 dB point; 2.672 times the -3 dB point for "
                        "equal stages",
    "eq_3_2_6_over_3db": "seed Eq. 3.2.6 divided by the exact -3 dB frequency",
}


@dataclass(frozen=True)
class Stage:
    """One R-C stage: an orifice (or none) and the accumulators on its downstream node."""

    orifice: Orifice | None
    node: str
    accumulators: tuple[Accumulator, ...]


@dataclass(frozen=True)
class Filter:
    """The filter in front of one loadframe, stages ordered from the tap to the loadframe."""

    loadframe: str
    tap: str
    stages: tuple[Stage, ...]

    @property
    def kind(self) -> str:
        """'close-coupled', 'RC' or 'N-stage RC'."""
        n = sum(1 for s in self.stages if s.orifice is not None)
        if n == 0:
            return "close-coupled"
        return "RC" if n == 1 else f"{n}-stage RC"


def find_filters(lab: Lab) -> list[Filter]:
    """The filters in front of each loadframe (see module docstring)."""
    parent, _ = tree(lab)
    accs: dict[str, list[Accumulator]] = {}
    for a in lab.accumulators:
        if a.side == "pressure":
            accs.setdefault(a.ports[0], []).append(a)
    out = []
    for lf in lab.loadframes:
        node = lf.ports[0]
        stages: list[Stage] = []
        while True:
            here = tuple(accs.get(node, ()))
            b, up = parent.get(node, (None, None))
            if isinstance(b, Orifice):
                stages.append(Stage(b, node, here))
                node = up
                continue
            if here:
                stages.append(Stage(None, node, here))
            break
        if stages:
            out.append(Filter(lf.name, node, tuple(reversed(stages))))
    return out


def ladder_response(r: list[float], c: list[float], f: np.ndarray) -> np.ndarray:
    """p_out/p_in of an R-C ladder driven by a pressure source, output open.

    Each stage is the chain matrix ``[[1, R], [0, 1]] @ [[1, 0], [sC, 1]]``; with the output open
    ``p_in = T_11 p_out``.
    """
    s = 2j * np.pi * np.asarray(f, dtype=float)
    t11 = np.ones_like(s)
    t12 = np.zeros_like(s)
    t21 = np.zeros_like(s)
    t22 = np.ones_like(s)
    for ri, ci in zip(r, c, strict=True):
        # multiply by [[1, R],[0,1]] then [[1,0],[sC,1]]
        a11, a12, a21, a22 = t11, t11 * ri + t12, t21, t21 * ri + t22
        t11, t12, t21, t22 = a11 + a12 * s * ci, a12, a21 + a22 * s * ci, a22
    return 1.0 / t11


def cutoff_3db(h: callable, f_lo: float = 1e-4, f_hi: float = 1e5) -> float:
    """Lowest frequency where ``|h(f)|`` falls to ``|h(0)|/sqrt(2)`` (-3.01 dB) [Hz]."""
    h0 = abs(h(np.array([f_lo * 1e-3]))[0])
    g = lambda lf: abs(h(np.array([10**lf]))[0]) - h0 / math.sqrt(2)  # noqa: E731
    grid = np.linspace(math.log10(f_lo), math.log10(f_hi), 400)
    vals = np.array([g(x) for x in grid])
    idx = np.flatnonzero(vals < 0)
    if idx.size == 0 or idx[0] == 0:
        return math.nan
    k = idx[0]
    return 10 ** brentq(g, grid[k - 1], grid[k], xtol=1e-12)


def rolloff(h: callable, fc: float) -> float:
    """Asymptotic roll-off [dB/decade], measured between 100 fc and 1000 fc."""
    a, b = abs(h(np.array([100 * fc]))[0]), abs(h(np.array([1000 * fc]))[0])
    return 20 * math.log10(b / a)


def second_order_cutoffs(r1: float, c1: float, r2: float, c2: float) -> dict[str, float]:
    """Natural and -3 dB frequencies of a loaded two-stage R-C ladder, in closed form.

    Parameters
    ----------
    r1, c1 : float
        First stage (from the tap): resistance [Pa s/m^3] and capacitance [m^3/Pa], > 0.
    r2, c2 : float
        Second stage (at the loadframe), > 0.

    Returns
    -------
    dict
        ``natural_hz`` (Eq. 3.2.6), ``cutoff_3db_hz`` and their ratio ``natural_over_3db``.

    Notes
    -----
    ``H(s) = 1 / (a s^2 + b s + 1)``, ``a = R1 C1 R2 C2``, ``b = R1 C1 + R2 C2 + R1 C2`` (stage 2
    loads stage 1 through ``R1 C2``).  ``|H(jw)|^2 = 1/2`` is the quadratic in ``w^2``
    ``a^2 w^4 + (b^2 - 2 a) w^2 - 1 = 0``, whose positive root is the -3 dB frequency.  For equal
    stages ``natural_over_3db = 1/sqrt((sqrt(53) - 7)/2) = 2.672``.

    Examples
    --------
    >>> round(second_order_cutoffs(1.0, 1.0, 1.0, 1.0)["natural_over_3db"], 3)
    2.672
    """
    if min(r1, c1, r2, c2) <= 0 or not all(map(math.isfinite, (r1, c1, r2, c2))):
        raise ValueError("require finite R1, C1, R2, C2 > 0")
    a = r1 * c1 * r2 * c2
    b = r1 * c1 + r2 * c2 + r1 * c2
    p = b * b - 2 * a
    w2 = (-p + math.sqrt(p * p + 4 * a * a)) / (2 * a * a)
    f3 = math.sqrt(w2) / (2 * math.pi)
    fn = 1 / (2 * math.pi * math.sqrt(a))
    return {"natural_hz": fn, "cutoff_3db_hz": f3, "natural_over_3db": fn / f3}


def _stage_values(flt: Filter, ctx: LinearContext) -> tuple[list[float], list[float]]:
    r = [st.orifice.resistance(ctx) for st in flt.stages if st.orifice is not None]
    c = [sum(a.capacitance(ctx) for a in st.accumulators) for st in flt.stages if st.orifice is not None]
    return r, c


def without_filter(lab: Lab, flt: Filter) -> Lab:
    """The lab with the filter's orifices short-circuited and its accumulators removed."""
    drop_acc = {a.name for st in flt.stages for a in st.accumulators}
    merge = {st.node: flt.tap for st in flt.stages if st.orifice is not None}
    drop_or = {st.orifice.name for st in flt.stages if st.orifice is not None}
    ren = lambda ports: tuple(merge.get(p, p) for p in ports)  # noqa: E731
    return lab.replace(
        orifices=tuple(replace(o, ports=ren(o.ports)) for o in lab.orifices if o.name not in drop_or),
        accumulators=tuple(replace(a, ports=ren(a.ports)) for a in lab.accumulators
                           if a.name not in drop_acc),
        loadframes=tuple(replace(lf, ports=ren(lf.ports)) for lf in lab.loadframes),
        volumes=tuple(replace(v, ports=ren(v.ports)) for v in lab.volumes),
    )


def analyse_filter(net: Network, flt: Filter, ripple_hz: float | None) -> dict[str, object]:
    """Cutoffs, roll-off and attenuations of one filter, ours beside the seed's formulas."""
    from linhydro.operating import context

    ctx = net.ctx
    seed_ctx = context(net.lab, net.op, seed_capacitance=True, line_segments=net.segments)
    out: dict[str, object] = {"loadframe": flt.loadframe, "kind": flt.kind, "tap": flt.tap,
                              "stages": []}
    for st in flt.stages:
        out["stages"].append({
            "orifice": st.orifice.name if st.orifice else None,
            "orifice_diameter": st.orifice.diameter if st.orifice else None,
            "node": st.node,
            "resistance": st.orifice.resistance(ctx) if st.orifice else None,
            "operating_flow": (st.orifice.operating_flow if st.orifice and st.orifice.operating_flow
                               is not None else (ctx.flow.get(st.orifice.name) if st.orifice else None)),
            "capacitance_gas": sum(a.capacitance(ctx) for a in st.accumulators),
            "capacitance_seed": sum(a.capacitance(seed_ctx) for a in st.accumulators),
        })
    if flt.kind != "close-coupled":
        for label, c_ctx in (("gas", ctx), ("seed", seed_ctx)):
            r, c = _stage_values(flt, c_ctx)
            h = lambda f, r=r, c=c: ladder_response(r, c, f)  # noqa: E731
            fc = cutoff_3db(h)
            res = {"cutoff_3db_hz": fc, "rolloff_db_per_decade": rolloff(h, fc) if math.isfinite(fc) else None,
                   "seed_eq_3_2_2_hz": 1 / (2 * math.pi * sum(r) * sum(c)),
                   "seed_eq_3_2_6_hz": (1 / (2 * math.pi * math.sqrt(math.prod(r) * math.prod(c))))
                   if len(r) == 2 else None}
            res["eq_3_2_6_over_3db"] = (res["seed_eq_3_2_6_hz"] / fc if res["seed_eq_3_2_6_hz"]
                                        and math.isfinite(fc) else None)
            res["meaning"] = {k: CUTOFF_MEANING[k] for k in CUTOFF_MEANING if res.get(k) is not None}
            if ripple_hz:
                res["attenuation_at_ripple_db"] = 20 * math.log10(abs(h(np.array([ripple_hz]))[0]))
            out[f"isolated_{label}"] = res
    if ripple_hz:
        bare = Network(without_filter(net.lab, flt), net.model, net.seed_capacitance, net.segments)
        src = f"{flt.loadframe}.demand"
        dst = f"{flt.tap}.pressure"
        with_f = abs(net.response([ripple_hz], [src], [dst])[0, 0, 0])
        without_f = abs(bare.response([ripple_hz], [src], [dst])[0, 0, 0])
        own_with = abs(net.response([ripple_hz], [src], [f"{flt.loadframe}.pressure"])[0, 0, 0])
        own_without = abs(bare.response([ripple_hz], [src], [f"{flt.loadframe}.pressure"])[0, 0, 0])
        out["ripple_hz"] = ripple_hz
        out["insertion_loss_tap_db"] = 20 * math.log10(with_f / without_f)
        out["insertion_loss_loadframe_db"] = 20 * math.log10(own_with / own_without)
    return out
