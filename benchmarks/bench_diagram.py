"""Speed of the ringing-scheme diagrams, and the agreement of their shortcuts.

Runs, on all CPUs of this machine (local worker processes):

1. the default two-parameter diagrams (l_r -1.3..0.23 step 0.01 by T 100..625
   step 12.5 = 6622 cells): settled after 38 minutes (at = 2400 s, early stop),
   perceived after 2 minutes (at = 120 s), and perceived with the quadratic launch;
2. the agreement of the early stop (and of logging turning points only in the
   analysed windows) with plain full runs -- ``bellopt.simulate`` to 2400 s with
   default options, then ``bellopt.classify`` -- on a spread sub-grid of 208
   cells (``--agreement full``: on all 6622 cells, about 3 minutes more);
3. the speed-up over the plain scipy ``solve_ivp`` reference
   (``tests/independent_scipy.py``), run in this process on a sample of cells:
   scipy's time for one cell (simulation only, one core) against the diagram's
   wall time per cell (both cores, everything included), and against bellopt's
   plain one-core simulation of the same cell, whose cost per DOP853 step is
   given against a bare step (``bare_step.py``) timed in the same run.

    python benchmarks/bench_diagram.py [--agreement spread|full] [--scipy-cells N]
"""
from __future__ import annotations

import argparse
import multiprocessing
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from bare_step import bare_step_seconds  # noqa: E402
from independent_scipy import simulate_scipy  # noqa: E402

import bellopt  # noqa: E402
from bellopt.diagram import Axis, Grid, compute_diagram  # noqa: E402

SPREAD = Grid(x=Axis("lr", -1.3, 0.2, 0.1), y=Axis("torque", 100, 625, 43.75))
SAMPLE = [(0.0, 229.6), (-0.7, 400.0), (-1.2, 600.0), (0.13, 300.0)]


def _plain(args):
    lr, torque, at, judge = args
    res = bellopt.simulate(lr=lr, torque=torque, t_end=at)
    return bellopt.classify(res, judge=judge).scheme


def _full_runs(grid, at, judge):
    cells = [grid.cell(i) for i in range(len(grid))]
    bellopt.simulate(t_end=0.01)
    ctx = multiprocessing.get_context("fork")
    with ProcessPoolExecutor(os.cpu_count(), mp_context=ctx) as ex:
        return np.array(list(ex.map(_plain, [(c["lr"], c["torque"], at, judge) for c in cells],
                                    chunksize=16)), dtype=object)


def _timed(**kw):
    t0 = time.perf_counter()
    d = compute_diagram(progress=False, **kw)
    return d, time.perf_counter() - t0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--agreement", choices=("spread", "full"), default="spread")
    ap.add_argument("--scipy-cells", type=int, default=len(SAMPLE),
                    help=f"cells of the scipy sample (at most {len(SAMPLE)})")
    args = ap.parse_args(argv)
    print(f"machine: {os.cpu_count()} CPUs; local worker processes, one per CPU")
    bellopt.simulate(t_end=0.01)  # compile or load the kernel outside the timings

    rows = []
    settled, t_set = _timed(judge="settled")
    rows.append(("settled after 38 min (at 2400 s), early stop", settled, t_set))
    perceived, t_per = _timed(judge="perceived")
    rows.append(("perceived after 2 min (at 120 s)", perceived, t_per))
    quad, t_quad = _timed(judge="perceived", schedule="quadratic")
    rows.append(("perceived after 2 min, quadratic launch", quad, t_quad))
    print("\nDefault diagrams, 154 x 43 = 6622 cells, each from rest:")
    for name, d, wall in rows:
        model = d.table["t_end"].sum()
        print(f"  {name:<48} {wall:7.1f} s wall  {len(d) / wall:7.0f} cells/s  "
              f"(model time {model / len(d):6.0f} s/cell, {d.table.stopped_early.mean():.0%} "
              f"stopped early)")

    grid = SPREAD if args.agreement == "spread" else Grid()
    d = settled if args.agreement == "full" else compute_diagram(grid, progress=False)
    t0 = time.perf_counter()
    ref = _full_runs(grid, 2400.0, "settled")
    t_ref = time.perf_counter() - t0
    same = d.table["scheme"].to_numpy(dtype=object) == ref
    print(f"\nEarly stop vs full 2400 s runs (simulate + classify, default options) on "
          f"{len(grid)} cells spread over the grid:")
    print(f"  identical schemes: {same.sum()} of {len(grid)} = {same.mean():.2%}  "
          f"(full runs took {t_ref:.1f} s wall for them; the settled diagram above "
          f"{t_set:.1f} s for all 6622)")
    for i in np.flatnonzero(~same)[:10]:
        r = d.table.iloc[i]
        print(f"    differs: l_r = {r.lr:g}, T = {r.torque:g}: {r.scheme} vs {ref[i]}")

    print("\nSpeed-up over scipy solve_ivp (tests/independent_scipy.py), same process:")
    sample = SAMPLE[:max(1, args.scipy_cells)]
    for at, label, d_wall in ((2400.0, "settled, 2400 s", t_set / len(settled)),
                              (120.0, "perceived, 120 s", t_per / len(perceived))):
        t_sc, t_bo, tries = [], [], 0
        for lr, torque in sample:
            t0 = time.perf_counter()
            simulate_scipy(at, lr=lr, amplitude=torque)
            t_sc.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            r = bellopt.simulate(lr=lr, torque=torque, t_end=at)
            t_bo.append(time.perf_counter() - t0)
            tries += r.stats["n_steps"] + r.stats["n_rejected"]
        sc, bo = float(np.mean(t_sc)), float(np.mean(t_bo))
        bare = bare_step_seconds()
        per = sum(t_bo) / tries
        print(f"  {label}: scipy {sc * 1e3:8.0f} ms/cell; bellopt.simulate {bo * 1e3:6.1f} "
              f"ms/cell ({sc / bo:5.0f}x, one core); diagram {d_wall * 1e3:6.2f} ms/cell wall "
              f"({sc / d_wall:6.0f}x)   [mean over {len(sample)} cells]")
        print(f"    bellopt.simulate per DOP853 step {per * 1e9:5.0f} ns = {per / bare:4.2f} bare "
              f"steps ({bare * 1e9:.0f} ns, same run)")


if __name__ == "__main__":
    main()
