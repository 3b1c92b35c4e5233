"""Multistability maps: every ringing scheme found stable at each cell of a diagram grid.

A from-rest diagram answers where a run *from rest* ends. Here each cell
also gets the schemes reached by

* the quadratic launch from rest (a second diagram on the same grid), and
* four *hysteresis sweeps*: along each line of the grid (each row up and
  down in ``x``, each column up and down in ``y``), the
  first cell runs from rest and every next cell starts from the final state
  of the previous one, so an attractor is carried along for as long as it
  exists and stays stable (a continuation by simulation).

Each sweep run is judged (settled judge, 120 s window) every ``check_every``
seconds and stops once two successive checks give the same periodic
scheme, at the latest after ``sweep_time`` seconds. A cell's
``stable_schemes`` are the distinct schemes of its from-rest, quadratic and
sweep runs (irregular motion, ``other``, counts as one attractor class).

What it can miss: an attractor whose basin none of these starts enters (one
that is never reached from rest at any cell of a grid line, or is reached
only in a region cut off along every grid line by a cell where it is lost);
an attractor lost and regained between two grid points; and it cannot tell
two different attractors of the same scheme apart. Sweep runs are judged
after at most ``sweep_time`` s (the from-rest diagram after 2400 s), so a
slowly settling motion may be counted as ``other``.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .._interrupt import stop_pool
from .._parallel import local_executor
from ..classify import EventWindow, classify
from ..diagram.compute import CellStatus
from ..orbit.periodic import OrbitNotFound
from ..params import ParameterError
from ..schemes import PROPER_SCHEMES
from ..sim.simulator import NO_PASSAGES, Simulator
from .api import continue_orbit, start_orbit
from .design import _first_boundary

__all__ = [
    "CONTINUED_SCHEMES",
    "SWEEPS",
    "CoexistenceMap",
    "CoexistenceOptions",
    "coexistence_map",
]

#: The four sweeps: (name, axis swept, direction).
SWEEPS = (("x_up", 0, 1), ("x_down", 0, -1), ("y_up", 1, 1), ("y_down", 1, -1))
#: Schemes whose periodic orbit the continuation follows (for boundaries and counts): the
#: proper schemes but sticking (the clapper resting on the bell is not continued).
CONTINUED_SCHEMES = tuple(s for s in PROPER_SCHEMES if s != "sticking")


@dataclass(frozen=True)
class CoexistenceOptions:
    """Settings of :func:`coexistence_map`.

    Attributes
    ----------
    sweep_time : float
        Longest run per cell of a sweep, s (>= 240).
    check_every : float
        Model time between settle checks of a sweep run, s.
    first_time : float
        Length of the from-rest run that starts each sweep, s.
    """

    sweep_time: float = 1200.0
    check_every: float = 120.0
    first_time: float = 2400.0

    def __post_init__(self):
        if not self.sweep_time >= 240:
            raise ParameterError(f"sweep_time must be >= 240 s, got {self.sweep_time!r}")
        if not (math.isfinite(self.check_every) and self.check_every > 0):
            raise ParameterError(f"check_every must be > 0 s, got {self.check_every!r}")


@dataclass(frozen=True, eq=False)
class CoexistenceMap(CellStatus):
    """What :func:`coexistence_map` returns.

    Attributes
    ----------
    table : pandas.DataFrame
        One row per cell: the from-rest diagram's columns, then
        ``scheme_quadratic``, one column per sweep (``sweep_x_up`` ...,
        the scheme the sweep run settled in), ``stable_schemes`` (``|``-joined,
        sorted) and ``n_stable``.
    grid : Grid
    options : CoexistenceOptions
    stats : dict
        ``wall`` (s), ``sweep_runs``, ``workers``.
    """

    table: object
    grid: object
    options: CoexistenceOptions
    stats: dict = field(default_factory=dict)

    def to_pandas(self):
        """The table (a copy)."""
        return self.table.copy()

    def to_dict(self) -> dict:
        """Summary: counts of cells by number of stable schemes, and of coexisting pairs."""
        t = self.table
        pairs = t.loc[t["n_stable"] >= 2, "stable_schemes"].value_counts()
        return {"cells": len(t),
                "n_stable": {int(k): int(v) for k, v in t["n_stable"].value_counts().items()},
                "coexisting": {str(k): int(v) for k, v in pairs.items()},
                "options": dict(self.options.__dict__), "stats": self.stats}

    def stable_mask(self, scheme: str) -> np.ndarray:
        """Boolean array (grid shape) of the cells where ``scheme`` is among the stable ones.

        Parameters
        ----------
        scheme : str
        """
        has = self.table["stable_schemes"].map(lambda s: scheme in s.split("|"))
        return has.to_numpy(dtype=bool).reshape(self.grid.shape)


def _cell_parameters(grid, bell, i):
    vals = grid.cell(i)
    lr, torque = vals.pop("lr"), vals.pop("torque")
    return (bell.replace(**vals) if vals else bell), lr, torque


def _settle(bell, lr, torque, x0, t_max, every):
    """Run from ``x0``; returns ``(scheme, final_state)``: stops when two successive
    checks give the same periodic scheme."""
    if x0 is not None:
        # a run that ended with the clapper resting on the bell: restart just off the contact
        # (the simulator starts in free flight; the clapper sticks again if it presses)
        x0 = np.array(x0, dtype=float)
        r = x0[1] - x0[0]
        if abs(r) >= bell.alpha * (1 - 1e-12):
            x0[1] = x0[0] + math.copysign(bell.alpha * (1 - 1e-9), r)
    sim = Simulator(bell, lr=lr, torque=torque, x0=x0, options=NO_PASSAGES)
    last, t = None, 240.0
    scheme = "other"
    while True:
        t = min(t, t_max)
        if sim.advance(t) != "ok":
            return f"({sim.status})", None
        c = classify(EventWindow(sim.events_since(t - 120.0), t))
        scheme = c.scheme
        if scheme == last and scheme != "other":
            break
        last = scheme
        if t >= t_max:
            break
        t += every
    return scheme, sim.x.copy()


def _sweep_line(task):
    """One sweep: ``(cells, schemes)`` along a line of cells."""
    grid, bell, cells, opts = task
    out, x = [], None
    for i in cells:
        b, lr, torque = _cell_parameters(grid, bell, i)
        if x is None:
            scheme, x = _settle(b, lr, torque, None, opts.first_time, opts.check_every)
        else:
            scheme, x = _settle(b, lr, torque, x, opts.sweep_time, opts.check_every)
        out.append(scheme)
    return cells, out


def _lines(shape, axis, direction):
    ny, nx = shape
    idx = np.arange(ny * nx).reshape(ny, nx)
    lines = [idx[r, :] for r in range(ny)] if axis == 0 else [idx[:, c] for c in range(nx)]
    return [list(map(int, ln[::direction])) for ln in lines]


def coexistence_map(diagram, *, quadratic=None, options: CoexistenceOptions | None = None,
                    workers: int | None = None, progress=None,
                    sweeps: dict | None = None) -> CoexistenceMap:
    """Stable schemes of every cell of a from-rest diagram's grid.

    Parameters
    ----------
    diagram : Diagram
        The from-rest diagram (constant drive); its grid, bell and schemes.
    quadratic : Diagram, optional
        The quadratic launch's diagram on the same grid (skipped if None).
    options : CoexistenceOptions, optional
    workers : int, optional
        Worker processes for the sweeps (default 2; 1 runs here).
    progress : callable, optional
        Called with ``(done, total)`` sweep lines.
    sweeps : dict, optional
        The sweep columns of an earlier map of the same diagram and options
        (``{"x_up": [scheme per cell], ...}``, from its table's ``sweep_*``
        columns): reused instead of run again.

    Returns
    -------
    CoexistenceMap
    """
    start = time.perf_counter()
    opts = CoexistenceOptions() if options is None else options
    grid, bell = diagram.grid, diagram.bell
    if grid.y is None:
        raise ParameterError("a multistability map needs a two-parameter grid")
    workers = 2 if workers is None else int(workers)
    if sweeps is not None:
        res = {name: list(sweeps[name]) for name, _, _ in SWEEPS}
    else:
        tasks = [(name, (grid, bell, line, opts)) for name, axis, direction in SWEEPS
                 for line in _lines(grid.shape, axis, direction)]
        res = _run_sweeps(tasks, len(grid), workers, progress)
    return CoexistenceMap(table=_map_table(diagram, quadratic, res), grid=grid, options=opts,
                          stats={"wall": time.perf_counter() - start, "sweep_runs": 4 * len(grid),
                                 "workers": workers})


def _run_sweeps(tasks, n: int, workers: int, progress) -> dict:
    """``{sweep name: [scheme per cell]}`` of the sweep lines ``tasks`` (``(name, task)``)."""
    res = {name: [None] * n for name, _, _ in SWEEPS}
    names = [name for name, _ in tasks]
    args = [task for _, task in tasks]
    if workers <= 1 or not tasks:
        results = map(_sweep_line, args)
    else:
        ex = local_executor(workers)
        results = ex.map(_sweep_line, args, chunksize=1)
    try:
        for done, (name, (cells, schemes)) in enumerate(zip(names, results), start=1):
            for i, s in zip(cells, schemes):
                res[name][i] = s
            if progress:
                progress(done, len(tasks))
    except BaseException:
        if workers > 1 and tasks:
            stop_pool(ex)  # an interrupt must not wait for the running sweeps
        raise
    if workers > 1 and tasks:
        ex.shutdown(wait=True)
    return res


def _map_table(diagram, quadratic, res: dict):
    """The diagram's table with the quadratic launch's scheme, the sweeps' and the stable set."""
    table = diagram.table.copy()
    if quadratic is not None:
        table["scheme_quadratic"] = quadratic.table["scheme"].to_numpy()
    for name, _, _ in SWEEPS:
        table[f"sweep_{name}"] = res[name]
    cols = ["scheme"] + (["scheme_quadratic"] if quadratic is not None else []) + \
        [f"sweep_{name}" for name, _, _ in SWEEPS]

    def found(row):
        return sorted({row[c] for c in cols if isinstance(row[c], str)
                       and not row[c].startswith("(") and row[c] != "failed"})

    sets = [found(r) for r in table[cols].to_dict("records")]
    table["stable_schemes"] = ["|".join(s) for s in sets]
    table["n_stable"] = [len(s) for s in sets]
    return table


def exact_boundaries(cmap: CoexistenceMap, *, bell, lr_values, schemes=CONTINUED_SCHEMES,
                     search: float = 30.0):
    """Stability boundaries in ``T`` of each scheme's orbit at chosen yoke offsets, by continuation.

    For each ``l_r`` column of the map and each run of consecutive cells where
    ``scheme`` is stable, its orbit is found at a cell of the run (one where a
    launch from rest reaches it, if any) and continued down and up in ``T``
    to two grid steps beyond the run; the first point where it loses
    stability, stops existing or changes scheme is the boundary.

    Parameters
    ----------
    cmap : CoexistenceMap
        On an ``l_r`` by ``T`` grid.
    bell : Bell
    lr_values : iterable of float
        Columns to compute, m (nearest grid values).
    schemes : sequence of str
    search : float
        Torque search of the starting orbit, N m.

    Returns
    -------
    pandas.DataFrame
        ``lr`` (m), ``scheme``, ``T_low``, ``T_high`` (N m; NaN if the continuation
        reached its range without a boundary), ``kind_low``, ``kind_high``, ``status``.
    """
    import pandas as pd


    g = cmap.grid
    if g.x.name != "lr" or g.y.name != "torque":
        raise ParameterError("exact boundaries need an l_r by T grid")
    t = cmap.table
    dT = g.y.step
    rows = []
    for lr in lr_values:
        lr = float(g.x.values[int(np.argmin(np.abs(g.x.values - lr)))])
        col = t[np.isclose(t["lr"], lr)].sort_values("torque")
        T = col["torque"].to_numpy()
        for scheme in schemes:
            has = np.array([scheme in s.split("|") for s in col["stable_schemes"]])
            rest = (col["scheme"] == scheme).to_numpy()
            k = 0
            while k < len(T):
                if not has[k]:
                    k += 1
                    continue
                j = k
                while j + 1 < len(T) and has[j + 1]:
                    j += 1
                pick = next((m for m in range(k, j + 1) if rest[m]), (k + j) // 2)
                row = {"lr": lr, "scheme": scheme, "T_low": math.nan, "T_high": math.nan,
                       "kind_low": "", "kind_high": "", "status": "ok"}
                try:
                    st = start_orbit(bell, lr=lr, torque=float(T[pick]), scheme=scheme,
                                     search=search)
                except OrbitNotFound as exc:
                    row["status"] = f"no orbit: {exc}"
                    rows.append(row)
                    k = j + 1
                    continue
                for side, to in (("low", max(T[k] - 2 * dT, 1.0)), ("high", T[j] + 2 * dT)):
                    res = continue_orbit(bell, lr=lr, torque=float(T[pick]), to=float(to),
                                         start=st, step=dT / 2)
                    v, kind = _first_boundary(res, scheme)
                    row[f"T_{side}"] = math.nan if v is None else float(v)
                    row[f"kind_{side}"] = kind or ""
                rows.append(row)
                k = j + 1
    return pd.DataFrame(rows, columns=["lr", "scheme", "T_low", "T_high", "kind_low",
                                       "kind_high", "status"])
