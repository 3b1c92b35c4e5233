"""The diagram's shortcuts give the same schemes as plain full simulations.

Shortcuts: a settled cell stops once periodic (EarlyStop), and turning points
are logged only in the analysed windows. Reference: ``bellopt.simulate`` to
``at`` with default options, then ``bellopt.classify``. The criterion: at
least 99.5 % identical cells on >= 200 cells spread over the whole grid.
"""
from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

import bellopt
from bellopt.diagram import DEFAULT_LR, DEFAULT_TORQUE, Axis, Grid, compute_diagram

#: 16 x 13 = 208 cells over the whole default range of l_r and T.
SPREAD = Grid(x=Axis("lr", -1.3, 0.2, 0.1), y=Axis("torque", 100, 625, 43.75))


def _plain(args):
    lr, torque, at, judge, schedule = args
    res = bellopt.simulate(lr=lr, torque=torque, t_end=at, launch=schedule)
    return bellopt.classify(res, judge=judge).scheme


def _reference(grid, at, judge, schedule="constant"):
    cells = [grid.cell(i) for i in range(len(grid))]
    args = [(c["lr"], c["torque"], at, judge, schedule) for c in cells]
    bellopt.simulate(t_end=0.01)  # the forked workers inherit the compiled kernel
    ctx = multiprocessing.get_context("fork")
    with ProcessPoolExecutor(2, mp_context=ctx) as ex:
        return np.array(list(ex.map(_plain, args, chunksize=8)), dtype=object)


def _agreement(d, ref):
    mine = d.table["scheme"].to_numpy(dtype=object)
    same = mine == ref
    bad = d.table.loc[~same, ["lr", "torque", "scheme"]].assign(full=ref[~same])
    return same.mean(), bad


def test_settled_early_stop_agrees_with_full_38_minute_runs():
    assert len(SPREAD) >= 200
    d = compute_diagram(SPREAD, judge="settled", workers=2)
    ref = _reference(SPREAD, 2400.0, "settled")
    share, bad = _agreement(d, ref)
    assert share >= 0.995, bad
    # the shortcut is used: most periodic cells stop well before 2400 s
    stopped = d.table["stopped_early"]
    assert stopped.mean() > 0.4
    assert (d.table.loc[stopped, "t_end"] < 2400.0).all()
    # and the map has the expected structure (a sanity check, not the shortcut's test)
    assert {"falling_2", "flying_2", "no_impact", "other"} <= set(d.table["scheme"])


def test_perceived_lean_logging_agrees_with_full_two_minute_runs():
    for schedule in ("constant", "quadratic"):
        d = compute_diagram(SPREAD, judge="perceived", launch=schedule, workers=2)
        ref = _reference(SPREAD, 120.0, "perceived", schedule)
        share, bad = _agreement(d, ref)
        assert share >= 0.995, (schedule, bad)


@pytest.mark.slow
def test_full_default_grid_agreement():
    """All 6622 cells (about 5 minutes on 2 cores)."""
    g = Grid(x=DEFAULT_LR, y=DEFAULT_TORQUE)
    d = compute_diagram(g, judge="settled", workers=2)
    share, bad = _agreement(d, _reference(g, 2400.0, "settled"))
    assert share >= 0.995, bad
