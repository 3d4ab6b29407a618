"""Linear screening of a catalogue: today's full solve per candidate against the low-rank screen (issue 17, item 3).

Both run on the same candidates in one process, one after the other: the full path as
``designer.search`` ran it before the low-rank screen (build each candidate's lab, then
:func:`designer.search.screen`: a whole nodal assembly and solve), and
:func:`designer.lowrank_screen.screen_designs` (one factorised base, a small system per
candidate, vectorised).  Prints candidates per second for each, the largest relative difference of
the figures and whether the rankings agree (by ripple, by crosstalk proxy, and the (cost, measure)
Pareto front the search confirms).

    python benchmarks/bench_screen.py [--lab seed_baseline] [--methods close-coupled,rc,rc2]
                                      [--target "lf2 error < 1 %"] [--full-sample N] [--repeat 3]

``--full-sample N`` runs the full solve on every k-th candidate only (about N of them; the
rankings are then compared on those); by default it runs all (about 2 minutes for the 1265
candidates of close-coupled, rc and rc2 on the seed catalogue).  Each low-rank run starts from
nothing (a new factorisation, new loadframe linearisations); the best of ``--repeat`` is printed
beside the first, with the CPU time's rate (the wall clock's depends on what else the machine
runs: the load average is printed).  One BLAS thread, as the search's workers.

    python benchmarks/bench_screen.py --lab benchmarks/labs/datasheet_two_frames.toml --target "frameB error < 1 %"
"""

from __future__ import annotations

import argparse
import os
import time

from threadpoolctl import threadpool_limits

import nonlinear.check  # noqa: F401  (imported before timing, as the search has it)
from designer.candidates import build, enumerate_designs, owned_volumes
from designer.catalogue import load_catalogue
from designer.lowrank_screen import screen_designs
from designer.search import Evaluation, pareto, screen
from designer.targets import parse_target
from linhydro.errors import LabError
from linhydro.lab import load_lab
from linhydro.network import choose_segments


def _ranks(evs: list, key: str) -> list[int]:
    return sorted(range(len(evs)), key=lambda i: (evs[i].linear[key], evs[i].cost))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lab", default="seed_baseline")
    ap.add_argument("--methods", default="close-coupled,rc,rc2")
    ap.add_argument("--target", default="lf2 error < 1 %")
    ap.add_argument("--full-sample", type=int, default=0, help="full-solve about N candidates (0: all)")
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    base = load_lab(a.lab)
    cat = load_catalogue()
    target = parse_target(a.target, base)
    lfs = [lf.name for lf in base.loadframes]
    designs = list(enumerate_designs(lfs, a.methods.split(","), [p.size for p in cat.accumulators],
                                     [p.size for p in cat.orifices], owned_volumes(base, lfs)))
    seg = choose_segments(base)
    with threadpool_limits(limits=1):
        ref = screen(base, None, target, cat, base, seg).linear["ripple_amplitude"]
        times, cpus = [], []
        for _ in range(max(1, a.repeat)):
            t0, c0 = time.perf_counter(), time.process_time()
            fast = screen_designs(base, designs, target, cat, seg, ref)
            times.append(time.perf_counter() - t0)
            cpus.append(time.process_time() - c0)
        n_fast = sum(ev is not None for ev in fast)     # figures, or infeasible as the full solve finds
        step = max(1, len(designs) // a.full_sample) if a.full_sample else 1
        idx = list(range(0, len(designs), step))
        t0, c0 = time.perf_counter(), time.process_time()
        full = []
        for i in idx:
            lab = build(base, designs[i])
            s2 = {**seg, **{ln.name: seg.get(ln.name, 1) for ln in lab.lines}}
            try:
                full.append(screen(lab, designs[i], target, cat, base, s2, ref))
            except LabError:             # infeasible, as the search counts it
                full.append(None)
        t_full, c_full = time.perf_counter() - t0, time.process_time() - c0
    print(f"lab {a.lab}, methods {a.methods}, built-in catalogue: {len(designs)} candidates "
          f"({n_fast} by low-rank updates, {len(designs) - n_fast} left to the full solve)")
    print(f"machine:      {os.cpu_count()} cores, load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(f"full solve:   {len(idx)} candidates in {t_full:.1f} s wall = {len(idx) / t_full:.1f} candidates/s "
          f"({len(idx) / c_full:.1f} per CPU second)")
    b = min(range(len(times)), key=times.__getitem__)
    print(f"low-rank:     {len(designs)} candidates in {times[0]:.3f} s wall on the first run = "
          f"{len(designs) / times[0]:.0f} candidates/s; best of {len(times)}: {times[b]:.3f} s = "
          f"{len(designs) / times[b]:.0f} candidates/s ({len(designs) / cpus[b]:.0f} per CPU second)")
    print(f"speed-up:     {len(designs) / times[b] / (len(idx) / t_full):.0f}x wall, "
          f"{len(designs) / cpus[b] / (len(idx) / c_full):.0f}x CPU")
    # the full path's own figures where the low-rank one declined; infeasible candidates compared apart
    bad_full = [k for k, f in enumerate(full) if f is None]
    bad_fast = [k for k, i in enumerate(idx) if isinstance(fast[i], LabError)]
    print(f"infeasible:   {len(bad_full)} by the full solve, {len(bad_fast)} by the low-rank screen, "
          f"{'the same' if bad_full == bad_fast else 'NOT the same'} candidates")
    keep = [k for k, f in enumerate(full) if f is not None]
    full = [full[k] for k in keep]
    got = [fast[idx[k]] if isinstance(fast[idx[k]], Evaluation) else full[n] for n, k in enumerate(keep)]
    worst = 0.0
    for e, f in zip(full, got, strict=True):
        for key in ("ripple_amplitude", "crosstalk_proxy"):
            x, y = e.linear[key], f.linear[key]
            worst = max(worst, abs(x - y) / abs(x) if x else abs(y))
    print(f"figures:      largest relative difference {worst:.2e} (ripple amplitude, crosstalk proxy)")
    for key in ("ripple_amplitude", "crosstalk_proxy"):
        same = _ranks(full, key) == _ranks(got, key)
        front = [e.design.label() for e in pareto(full, lambda e, k=key: (e.cost, e.linear[k]))]
        front_fast = [e.design.label() for e in pareto(got, lambda e, k=key: (e.cost, e.linear[k]))]
        print(f"ranking by {key}: {'same' if same else 'DIFFERENT'}; (cost, {key}) Pareto front "
              f"{'same' if front == front_fast else 'DIFFERENT'} ({len(front)} designs)")


if __name__ == "__main__":
    main()
