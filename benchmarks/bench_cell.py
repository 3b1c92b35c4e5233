"""Where a diagram cell's time goes: the compiled kernel against the Python around it.

Runs a sub-grid of the default diagram (``l_r`` -1.3..0.23 step 0.04 by ``T``
100..625 step 50 = 429 cells) in this process (``workers=1``), for both judges,
and splits the process time per cell into the kernel's calls
(``bellopt.sim._kernel.run``, numba's dispatch included) and everything else
(classification, early-stop checks, event-log handling, rows, the chunk
round trip). Process time, best of ``--repeats`` runs, so that other load on
the machine inflates it little. Last, the speed-up over the plain scipy
``solve_ivp`` reference (``tests/independent_scipy.py``) on one cell of the
sub-grid, run in this process.

    python benchmarks/bench_cell.py [--repeats N]
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from independent_scipy import simulate_scipy  # noqa: E402

import bellopt  # noqa: E402
from bellopt.diagram import Axis, Grid, compute_diagram  # noqa: E402
from bellopt.sim import _kernel  # noqa: E402

GRID = Grid(x=Axis("lr", -1.3, 0.23, 0.04), y=Axis("torque", 100, 625, 50))


def _split(judge: str, repeats: int):
    """Best (rest, total, kernel) process seconds per cell over ``repeats`` runs."""
    run, spent = _kernel.run, [0.0]

    def timed(*args):
        t = time.process_time()
        out = run(*args)
        spent[0] += time.process_time() - t
        return out

    _kernel.run = timed  # the simulator looks the kernel up at each call
    best = None
    try:
        for _ in range(repeats):
            spent[0] = 0.0
            t0 = time.process_time()
            compute_diagram(GRID, judge=judge, workers=1, progress=False)
            total = time.process_time() - t0
            cand = (total - spent[0], total, spent[0])
            best = cand if best is None or cand[0] < best[0] else best
    finally:
        _kernel.run = run
    return tuple(v / len(GRID) for v in best)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    tiny = Grid(x=Axis("lr", 0, 0.01, 0.01), y=Axis("torque", 200, 210, 10))
    for judge in ("perceived", "settled"):  # compile or load everything outside the timings
        compute_diagram(tiny, judge=judge, workers=1, progress=False)
    print(f"{len(GRID)} cells, one process, process time per cell (best of {args.repeats}):")
    for judge in ("perceived", "settled"):
        rest, total, kern = _split(judge, args.repeats)
        print(f"  {judge:9s}: total {total * 1e3:6.3f} ms; kernel {kern * 1e3:6.3f} ms; "
              f"Python around it {rest * 1e3:6.3f} ms ({rest / total:5.1%})")
    lr, torque, at = 0.1, 300.0, 120.0
    t0 = time.perf_counter()
    simulate_scipy(at, lr=lr, amplitude=torque)
    t_sc = time.perf_counter() - t0
    t0 = time.perf_counter()
    bellopt.simulate(lr=lr, torque=torque, t_end=at)
    t_bo = time.perf_counter() - t0
    print(f"scipy reference, l_r = {lr}, T = {torque}, {at:g} s: {t_sc * 1e3:.0f} ms; "
          f"bellopt.simulate {t_bo * 1e3:.2f} ms ({t_sc / t_bo:.0f}x, same process)")


if __name__ == "__main__":
    main()
