"""The 2-minute diagram under bellopt's own launch: every cell launched onto its settled scheme.

:func:`compute_best_diagram` judges every cell at ``at`` (2 minutes by
default, judge ``"perceived"``) as :func:`~bellopt.diagram.compute_diagram`
does, but each cell's launch is chosen by
:func:`bellopt.launches.best_launch`: constant drive if that already
rings the target at 2 minutes, else the first launch of the pumping + landing
family that does, else pumping alone, else the quadratic launch. The target is the scheme the
cell settles in from rest with constant drive (38 minutes): computed in the
same run (one settled cell run, with early stop), or read from a settled
diagram (``target_from``), whose ``bell_amplitude`` is the landing's aim.

Per cell the row holds the usual diagram columns for the chosen launch plus
:data:`BEST_COLUMNS`; the realised schedules are the tidy
:attr:`BestLaunchDiagram.launches` table (``launches.csv``). Cells run in
chunks on local processes or Dask and resume like every diagram
(:mod:`bellopt.diagram_run`). A cell that raises is a row with
``status = "error"``; a cell whose target no launch reached has
``launch_status = "missed"``.
"""
from __future__ import annotations

import hashlib
import math
import time
import traceback
from dataclasses import dataclass, replace

import numpy as np

from .._io import json_safe, write_csv
from ..classify import SCHEMES
from ..launches import AmaxRule, LandingOptions, best_launch
from ..params import ParameterError
from ..schemes import PROPER_SCHEMES
from ..sim.schedules import Constant, QuadraticLaunch
from ._cell import ROW_COLUMNS, run_cell
from ._run import run_cells
from .compute import LAUNCH_DIAGRAMS, Diagram, _prepare, read_diagram
from .grid import Grid

__all__ = [
    "BEST_COLUMNS",
    "PROPER_SCHEMES",
    "BestLaunchDiagram",
    "BestSpec",
    "compute_best_diagram",
    "launch_comparison",
    "run_best_chunk",
]

#: The proper ringing schemes (a listener calls them ringing).
#: Columns a best-launch row adds after :data:`~bellopt.diagram_cell.ROW_COLUMNS`.
BEST_COLUMNS = ("target_scheme", "target_amplitude", "scheme_constant", "scheme_quadratic",
                "launch_kind", "launch_time", "peak_torque", "amax", "launch_status",
                "reach_time", "launch_candidates", "launch_shots", "launch_cpu")
#: Targets a launch is searched for (no periodic motion to land on in "other").
_AIMABLE = tuple(s for s in SCHEMES if s != "other")


@dataclass(frozen=True)
class BestSpec:
    """Everything a best-launch cell needs but its index.

    Attributes
    ----------
    judged : CellSpec
        The 2-minute judgement (its ``schedule`` is replaced per candidate).
    settled : CellSpec or None
        The from-rest constant-drive settled run giving the target; None when
        ``targets`` is given.
    targets : tuple or None
        ``(scheme, bell_amplitude_rad)`` per cell, in cell order.
    amax : AmaxRule
    landing : LandingOptions
    """

    judged: object
    settled: object
    targets: tuple | None
    amax: AmaxRule
    landing: LandingOptions


def _target(spec: BestSpec, i: int):
    if spec.targets is not None:
        scheme, amp = spec.targets[i]
        return scheme, float(amp)
    row = run_cell(spec.settled, i)
    return row["scheme"], float(row["bell_amplitude"])


def _best_row(spec: BestSpec, i: int) -> dict:
    start = time.process_time()
    params = spec.judged.grid.cell(i)
    lr, torque = params.pop("lr"), params.pop("torque")
    bell = spec.judged.bell.replace(**params) if params else spec.judged.bell
    target, amp = _target(spec, i)
    cache = {}

    def judge(schedule):
        key = repr(schedule)
        if key not in cache:
            cache[key] = run_cell(replace(spec.judged, schedule=schedule), i)
        return cache[key]["scheme"], cache[key]

    amax = spec.amax(torque, lr, bell)
    s_const, _ = judge(Constant())
    s_quad, _ = judge(QuadraticLaunch.for_bell(bell))
    if target in _AIMABLE:
        choice = best_launch(judge, bell=bell, lr=lr, torque=torque, target=target,
                             target_amplitude=amp, amax=amax, options=spec.landing)
        status = choice.status
    else:
        choice = best_launch(judge, bell=bell, lr=lr, torque=torque, target=target,
                             target_amplitude=math.nan, amax=amax,
                             options=replace(spec.landing, quadratic=False))
        status = "no_target"
    row = dict(choice.judged)
    row.update(target_scheme=target, target_amplitude=amp, scheme_constant=s_const,
               scheme_quadratic=s_quad, launch_kind=choice.kind,
               launch_time=choice.launch_time, peak_torque=choice.peak_torque, amax=amax,
               launch_status=status, reach_time=choice.details.get("reach_time", math.nan),
               launch_candidates=len(cache), launch_shots=choice.shots,
               launch_cpu=time.process_time() - start,
               launch=[list(r) for r in choice.rows])
    return row


def _error_row(spec: BestSpec, i: int, exc: Exception) -> dict:
    tb = traceback.extract_tb(exc.__traceback__)
    where = f" (at {tb[-1].filename.rsplit('/', 1)[-1]}:{tb[-1].lineno})" if tb else ""
    row = {"cell": int(i)}
    row.update(spec.judged.grid.cell(i))
    row.update({k: math.nan for k in ROW_COLUMNS + BEST_COLUMNS})
    row.update(scheme="failed", impacts_per_period=0, sides="", courses="", stopped_early=False,
               status="error", message=f"{type(exc).__name__}: {exc}{where}",
               target_scheme="", scheme_constant="", scheme_quadratic="", launch_kind="",
               launch_status="error", launch_candidates=0, launch_shots=0, launch=[])
    return row


def run_best_chunk(spec: BestSpec, cells) -> tuple:
    """Rows of ``cells`` (grid indices) and the wall time spent, s.

    Parameters
    ----------
    spec : BestSpec
    cells : iterable of int

    Returns
    -------
    rows : list of dict
    wall : float
        s.
    """
    start = time.perf_counter()
    rows = []
    for i in cells:
        try:
            rows.append(_best_row(spec, int(i)))
        except Exception as exc:  # noqa: BLE001 -- a failing cell must not stop the run
            rows.append(_error_row(spec, int(i), exc))
    return rows, time.perf_counter() - start


@dataclass(frozen=True, eq=False)
class BestLaunchDiagram(Diagram):
    """A 2-minute diagram under the best launch: a :class:`~bellopt.diagram.Diagram` plus

    Attributes
    ----------
    launches : pandas.DataFrame
        Tidy schedules: ``cell``, ``t_start`` (s), ``t_end`` (s), ``amplitude``
        (N m); a cell with no rows runs at ``T`` throughout (or, with
        ``launch_kind == "quadratic"``, the quadratic launch).
    amax_rule : str
    targets : str
        Where the targets came from.

    Notes
    -----
    The table's columns beyond the diagram's are :data:`BEST_COLUMNS`:
    ``target_scheme``, ``target_amplitude`` (rad), the 2-minute scheme with
    constant drive and with the quadratic launch, ``launch_kind``,
    ``launch_time`` (s), ``peak_torque`` (N m), ``amax`` (N m),
    ``launch_status`` (``ok``, ``missed``, ``no_target``, ``error``),
    ``reach_time`` (s: when pumping at ``amax`` from rest first swings to the
    target amplitude; inf if not within 120 s),
    ``launch_candidates`` (full runs judged), ``launch_shots`` (short shooting
    runs) and ``launch_cpu`` (CPU s of the cell).
    """

    launches: object = None
    amax_rule: str = "default"
    targets: str = "computed"

    def save(self, out_dir, *, stem: str = "diagram") -> list:
        """Write the diagram's files (see :meth:`Diagram.save`) and ``launches.csv``.

        Parameters
        ----------
        out_dir : path
        stem : str
            Base name of the table files.

        Returns
        -------
        list of Path
        """
        from pathlib import Path

        paths = super().save(out_dir, stem=stem)
        p = Path(out_dir) / "launches.csv"
        write_csv(p, self.launches)
        return paths + [p]

    @property
    def meta(self) -> dict:
        """JSON-ready description, with the launch rule and the target source."""
        return dict(super().meta, amax_rule=self.amax_rule, targets=self.targets)


def _targets_from(path, grid: Grid):
    """``(scheme, bell_amplitude)`` per cell of ``grid`` from a settled diagram holding
    every one of its cells (the same grid or a finer one)."""
    d = read_diagram(path)
    if d.judge not in ("settled", "?"):
        raise ParameterError(f"--target-from {path}: a {d.judge} diagram; the targets must come "
                             f"from a settled one")
    t = d.table
    cols = grid.columns()
    names = list(cols)
    missing = [n for n in names if n not in t]
    if missing:
        raise ParameterError(f"--target-from {path}: no column {missing[0]!r}")
    def key(vals):
        return tuple(round(float(v), 9) for v in vals)
    index = {key(v): k for k, v in enumerate(zip(*(t[n].to_numpy(float) for n in names)))}
    scheme, amp = t["scheme"].to_numpy(object), t["bell_amplitude"].to_numpy(float)
    targets = []
    for _i, vals in enumerate(zip(*(np.asarray(cols[n], float) for n in names))):
        k = index.get(key(vals))
        if k is None:
            where = ", ".join(f"{n} = {v:g}" for n, v in zip(names, vals))
            raise ParameterError(f"--target-from {path}: no cell at {where}")
        targets.append((str(scheme[k]), float(amp[k])))
    targets = tuple(targets)
    digest = hashlib.sha1(repr(targets).encode()).hexdigest()[:16]
    return targets, digest


def _tables(rows, grid):
    import pandas as pd

    launches = [(r["cell"], a, b, amp) for r in rows for a, b, amp in r.pop("launch")]
    params = ["cell", "lr", "torque"] + [n for n in grid.names if n not in ("lr", "torque")]
    df = pd.DataFrame.from_records(rows, columns=params + list(ROW_COLUMNS) + list(BEST_COLUMNS))
    df["impacts_per_period"] = df["impacts_per_period"].astype(int)
    df["stopped_early"] = df["stopped_early"].astype(bool)
    lt = pd.DataFrame.from_records(launches, columns=["cell", "t_start", "t_end", "amplitude"])
    return df, lt


def compute_best_diagram(grid: Grid | None = None, *, at: float | None = None, bell=None,
                         target_from=None, amax_rule: AmaxRule | str = "default",
                         landing: LandingOptions | None = None, workers: int | None = None,
                         client=None, scheduler: str | None = None, out_dir=None,
                         chunk_size: int | None = None, progress: bool | None = None,
                         overwrite: bool = False) -> BestLaunchDiagram:
    """The 2-minute perceived diagram with each cell launched onto its settled scheme.

    Parameters
    ----------
    grid : Grid, optional
        Default: the paper's ``l_r`` by ``T`` grid (6622 cells).
    at : float, optional
        Judging time, s (default 120: the scheme perceived after 2 minutes).
    bell : Bell, optional
        Default: the reference bell.
    target_from : path, optional
        A settled diagram on the same grid (its directory or CSV) giving each
        cell's target scheme and bell amplitude; default: computed here (a
        38-minute from-rest constant-drive run per cell, stopped once settled).
    amax_rule : AmaxRule or str
        ``A_max`` per cell (default ``max(2 T, peak of the quadratic launch)``;
        ``"factor:C"``, ``"fixed:N"``).
    landing : LandingOptions, optional
        The launch family.
    workers, client, scheduler, out_dir, chunk_size, progress, overwrite
        As in :func:`~bellopt.diagram.compute_diagram` (``out_dir`` also gets
        ``launches.csv``).

    Returns
    -------
    BestLaunchDiagram

    Raises
    ------
    ParameterError
        Bad grid, time, rule, target diagram or output directory, before any cell runs.
    """
    grid = Grid() if grid is None else grid
    if isinstance(grid, Grid) and grid.y is None:
        raise ParameterError("compute_best_diagram needs two axes")
    rule = amax_rule if isinstance(amax_rule, AmaxRule) else AmaxRule.parse(amax_rule)
    landing = LandingOptions() if landing is None else landing
    judged, manifest = _prepare(grid, "perceived", at, None, bell, None, None, None, False)
    targets, settled, source = None, None, "computed (settled at 2400 s from rest, constant)"
    if target_from is not None:
        targets, digest = _targets_from(target_from, grid)
        source = f"{target_from} (sha1 {digest})"
        manifest["targets"] = digest
    else:
        settled, _ = _prepare(grid, "settled", None, None, judged.bell, True, None, None, False)
        manifest["targets"] = "computed"
    manifest.update(launch="best", amax_rule=str(rule), landing=json_safe(landing))
    spec = BestSpec(judged=judged, settled=settled, targets=targets, amax=rule, landing=landing)
    rows, stats = run_cells(run_best_chunk, spec, len(grid), manifest=manifest, out_dir=out_dir,
                            workers=workers, client=client, scheduler=scheduler,
                            chunk_size=chunk_size, progress=progress, overwrite=overwrite)
    table, launches = _tables(rows, grid)
    stats = dict(stats, cpu_per_cell=float(np.nanmean(table["launch_cpu"].to_numpy(float))))
    d = BestLaunchDiagram(table=table, grid=grid, judge="perceived", at=judged.at,
                          window=judged.window, launch="best", bell=judged.bell,
                          early_stop=None, stats=stats, launches=launches, amax_rule=str(rule),
                          targets=source)
    if out_dir is not None:
        d.save(out_dir)
    return d


LAUNCH_DIAGRAMS["best"] = compute_best_diagram


def launch_comparison(diagram: BestLaunchDiagram):
    """Cells on their settled proper scheme at 2 minutes, per scheme and launch.

    Parameters
    ----------
    diagram : BestLaunchDiagram or Diagram
        Its table needs ``target_scheme``, ``scheme_constant``,
        ``scheme_quadratic`` (a best-launch diagram, or one read back from its
        directory with :func:`~bellopt.diagram.read_diagram`).

    Returns
    -------
    pandas.DataFrame
        One row per proper scheme and a ``total`` row: ``settled`` (cells whose
        target is that scheme), ``constant``, ``quadratic``, ``best`` (of them,
        cells on it at 2 minutes) and ``best_pct`` (%).
    """
    import pandas as pd

    t = diagram.table
    out = []
    for s in PROPER_SCHEMES + ("total",):
        sel = t["target_scheme"].isin(PROPER_SCHEMES) if s == "total" else t["target_scheme"] == s
        sub = t[sel]
        tgt = sub["target_scheme"]
        n = len(sub)
        best = int((sub["scheme"] == tgt).sum())
        out.append({"scheme": s, "settled": n,
                    "constant": int((sub["scheme_constant"] == tgt).sum()),
                    "quadratic": int((sub["scheme_quadratic"] == tgt).sum()),
                    "best": best, "best_pct": 100.0 * best / n if n else math.nan})
    return pd.DataFrame(out)
