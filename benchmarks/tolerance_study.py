"""Which integration tolerance do the ringing-scheme diagrams need?

Computes the default settled (38 min) and perceived (2 min) diagrams at the
default ``rtol = 1e-10`` and at looser tolerances (``atol = rtol / 100`` as
by default), optionally with a longer largest step (``RTOL:MAX_STEP``),
compares them cell by cell with the ``1e-10`` diagram and sorts
every cell whose scheme changes into one of

- ``irregular``: the scheme is ``other`` at one of the tolerances (no period
  found: a chaotic or very long transient, where any perturbation -- a
  tolerance, a compiler -- changes the motion after a while);
- ``near_grazing``: ``no_impact`` at one of them (the clapper just reaches, or
  just misses, the bell: an arbitrarily small change decides it);
- ``scheme_boundary``: the cell touches (4-neighbourhood) a cell of another
  scheme in the ``1e-10`` diagram -- between two attractors, where two of them
  may coexist (multistability) and the basin decides;
- ``interior``: none of these (a real accuracy problem).

Writes ``results/tolerance/<judge>_rtol<r>.csv`` (the diagram tables, not kept in git),
``results/tolerance/changes.csv`` (every changed cell with its class) and
``results/tolerance/summary.md`` (counts, agreement, wall times), and prints
the summary. A looser tolerance qualifies for the diagrams only if at least
99.5 % of the cells are identical and no changed cell is ``interior``.

    python benchmarks/tolerance_study.py [--rtol 1e-9 1e-8 1e-9:0.2 ...] [--judges settled perceived]
                                         [--every N]

``--every N`` keeps every N-th ``l_r`` column of the default grid (a sub-grid,
for a quick look); the default is the full 6622-cell grid.
"""
from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np
import pandas as pd

import bellopt
from bellopt.diagram import Axis, Grid, compute_diagram

OUT = Path(__file__).resolve().parents[1] / "results" / "tolerance"
REFERENCE = 1e-10
THRESHOLD = 0.995


def _grid(every: int) -> Grid:
    g = Grid()
    if every == 1:
        return g
    x = g.x
    return Grid(x=Axis(x.name, x.start, x.stop, x.step * every), y=g.y)


def _classify_changes(grid: Grid, ref: np.ndarray, other: np.ndarray) -> np.ndarray:
    """Class of every cell (``""`` where the schemes agree); see the module notes."""
    ny, nx = grid.shape
    r = ref.reshape(ny, nx)
    boundary = np.zeros((ny, nx), bool)
    boundary[:, 1:] |= r[:, 1:] != r[:, :-1]
    boundary[:, :-1] |= r[:, 1:] != r[:, :-1]
    boundary[1:, :] |= r[1:, :] != r[:-1, :]
    boundary[:-1, :] |= r[1:, :] != r[:-1, :]
    boundary = boundary.reshape(-1)
    cls = np.full(len(ref), "", dtype=object)
    changed = ref != other
    for i in np.flatnonzero(changed):
        if "other" in (ref[i], other[i]):
            cls[i] = "irregular"
        elif "no_impact" in (ref[i], other[i]):
            cls[i] = "near_grazing"
        elif boundary[i]:
            cls[i] = "scheme_boundary"
        else:
            cls[i] = "interior"
    return cls


def _variant(text: str) -> tuple[float, float]:
    """``"RTOL"`` or ``"RTOL:MAX_STEP"`` -> (rtol, max_step); max_step defaults to the simulator's."""
    rtol, _, step = text.partition(":")
    return float(rtol), float(step) if step else bellopt.SimulationOptions().max_step


def _label(rtol: float, max_step: float) -> str:
    return f"{rtol:g}" + ("" if max_step == bellopt.SimulationOptions().max_step
                          else f", max step {max_step:g} s")


def _run(grid: Grid, judge: str, rtol: float, max_step: float):
    opts = bellopt.SimulationOptions(rtol=rtol, atol=rtol / 100, max_step=max_step)
    t0 = time.perf_counter()
    d = compute_diagram(grid, judge=judge, simulation=opts, progress=False)
    return d.table, time.perf_counter() - t0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rtol", type=_variant, nargs="+", default=[_variant("1e-9"), _variant("1e-8")],
                    metavar="RTOL[:MAX_STEP]",
                    help="looser settings to compare (max step in s; default the simulator's)")
    ap.add_argument("--judges", nargs="+", default=["settled", "perceived"],
                    choices=["settled", "perceived"])
    ap.add_argument("--every", type=int, default=1, help="keep every N-th l_r column")
    args = ap.parse_args(argv)
    grid = _grid(args.every)
    OUT.mkdir(parents=True, exist_ok=True)
    bellopt.simulate(t_end=0.01)  # compile or load the kernel outside the timings
    lines = [(f"# Tolerance study of the default diagrams ({len(grid)} cells"
             f"{'' if args.every == 1 else f', every {args.every}th l_r column'})"), "",
             (f"Machine: {os.cpu_count()} CPUs shared with other work (load average at the start "
             f"{os.getloadavg()[0]:.1f}); local worker processes, one per CPU. Each diagram "
             f"compared cell by cell with the one at rtol = {REFERENCE:g}."), "",
             ("| judge | rtol | wall time, s | identical cells | irregular | near grazing | "
             "scheme boundary | interior | qualifies |"), "|---|---|---|---|---|---|---|---|---|"]
    changes = []
    for judge in args.judges:
        ref_table, ref_wall = _run(grid, judge, REFERENCE, bellopt.SimulationOptions().max_step)
        ref_table.to_csv(OUT / f"{judge}_rtol{REFERENCE:g}.csv", index=False)
        ref = ref_table["scheme"].to_numpy(dtype=object)
        lines.append(f"| {judge} | {REFERENCE:g} | {ref_wall:.1f} | reference | | | | | |")
        print(lines[-1], flush=True)
        for rtol, max_step in args.rtol:
            table, wall = _run(grid, judge, rtol, max_step)
            table.to_csv(OUT / f"{judge}_rtol{rtol:g}_step{max_step:g}.csv", index=False)
            other = table["scheme"].to_numpy(dtype=object)
            cls = _classify_changes(grid, ref, other)
            same = float(np.mean(ref == other))
            counts = {k: int(np.sum(cls == k)) for k in ("irregular", "near_grazing",
                                                          "scheme_boundary", "interior")}
            ok = same >= THRESHOLD and counts["interior"] == 0
            lines.append(f"| {judge} | {_label(rtol, max_step)} | {wall:.1f} | {int(np.sum(ref == other))} "
                         f"({same:.2%}) | {counts['irregular']} | {counts['near_grazing']} | "
                         f"{counts['scheme_boundary']} | {counts['interior']} | "
                         f"{'yes' if ok else 'no'} |")
            print(lines[-1], flush=True)
            for i in np.flatnonzero(cls != ""):
                changes.append({"judge": judge, "rtol": rtol, "max_step": max_step,
                                "cell": int(ref_table.cell[i]),
                                "lr": float(ref_table.lr[i]), "torque": float(ref_table.torque[i]),
                                "scheme_ref": ref[i], "scheme": other[i], "class": cls[i]})
    pd.DataFrame(changes, columns=["judge", "rtol", "max_step", "cell", "lr", "torque", "scheme_ref",
                                   "scheme", "class"]).to_csv(OUT / "changes.csv", index=False)
    lines += ["", (f"A tolerance qualifies if at least {THRESHOLD:.1%} of the cells are identical "
              "and no changed cell is `interior` (see the module notes of "
              "`benchmarks/tolerance_study.py` for the classes).")]
    (OUT / "summary.md").write_text("\n".join(lines) + "\n")
    print(f"wrote {OUT}/summary.md, changes.csv and the tables")


if __name__ == "__main__":
    main()
