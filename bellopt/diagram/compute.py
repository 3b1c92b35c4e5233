"""Ringing-scheme diagrams (docs/model.rst, 'Diagrams'): one entry function per diagram.

* :func:`compute_diagram` -- the two-parameter diagram: the ringing scheme of
  every cell of a :class:`~bellopt.diagram.Grid` (default: ``l_r`` -1.3 to
  0.23 m step 0.01 by ``T`` 100 to 625 N m step 12.5, 6622 cells), each run
  from rest. Returns a :class:`Diagram`.
* :func:`compute_diagram_1d` -- the one-parameter diagram: the scheme and the
  three indicators of docs/model.rst, 'Ringing schemes' (``|w2|`` at ``phi2 = 0``, ``w2`` after
  each impact, ``E_d`` at each impact) over the analysis window, against one
  parameter. Returns a :class:`Diagram1D`.
* :func:`compare_diagrams` -- which cells changed between two diagrams.

Conventions
-----------
``judge="settled"`` with ``at=2400``: "the scheme reached after 38 minutes" =
2280 s of transient plus the classifier's 120 s settled window, judged on
``[2280, 2400]``. ``judge="perceived"`` with ``at=120``: "the scheme perceived
after 2 minutes", judged on the last 40 s (the perceived window). These are
the defaults of ``at`` for each judge. Any launch schedule may be used
(``launch="quadratic"`` for the reference launch).

Cells stop early once their motion has settled (``bellopt.diagram._cell``);
``early_stop=None`` runs every cell to ``at``. Work is spread over local worker
processes or a Dask cluster and written in chunks, so a killed run resumes
(``bellopt.diagram._run``). This module never imports matplotlib; figures
are drawn by :mod:`bellopt.diagram.plot` from the results.
"""
from __future__ import annotations

import dataclasses
import json
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._io import EXACT_KEYS, json_safe, write_csv, write_json, write_parquet
from ..classify import DEFAULT_AT, DEFAULT_WINDOW, JUDGES, SCHEMES, ClassifierOptions
from ..params import Bell, ParameterError, heart_of_lodz, renamed_keyword
from ..sim.schedules import as_schedule
from ..sim.simulator import SimulationOptions
from ._cell import LOAD_COLUMNS, ROW_COLUMNS, CellSpec, EarlyStop, run_chunk
from ._run import run_cells
from .grid import DEFAULT_LR, DEFAULT_TORQUE, Axis, Grid

__all__ = ["compute_diagram", "compute_diagram_1d", "compare_diagrams", "read_diagram",
           "Diagram", "Diagram1D", "DiagramDifference", "Grid", "Axis", "EarlyStop",
           "DEFAULT_AT", "DEFAULT_LR", "DEFAULT_TORQUE", "TABLE_SCHEMES", "DIAGRAM_SIMULATION"]

#: Default judging time per judge, s: 38 min + 120 s window; 2 minutes.
#: Values of the ``scheme`` column: the classifier's schemes and ``failed``
#: (the cell raised an exception; see its ``status`` and ``message``).
TABLE_SCHEMES = SCHEMES + ("failed",)
#: Integration options of the diagrams' cells: looser than a single simulation's
#: (rtol 1e-10, max step 0.1 s). ``benchmarks/tolerance_study.py`` found these to
#: change the scheme of 2 of the 6622 settled and 2 of the 6622 perceived default
#: cells, all irregular ones (chaotic or very long transients), for 23-30 % less time
#: (docs/guide/simulator.md, 'Tolerance study'). ``phi2 = 0`` passages are logged
#: only for one-parameter diagrams (their indicators).
DIAGRAM_SIMULATION = SimulationOptions(rtol=1e-8, atol=1e-10, max_step=0.2,
                                       record_zero_passages=False)
_VERSION = 1  # of the chunk format; part of the run description
#: Diagrams in which each cell gets its own launch, by the ``schedule`` string of
#: :func:`compute_diagram` that asks for them. :mod:`.best` builds on this module and enters
#: ``"best"`` here when it is imported (the package imports it), so this module imports it not.
LAUNCH_DIAGRAMS = {}


def table_status(table) -> tuple:
    """``(status, message)`` of a table of cells with ``status`` and ``message`` columns.

    Parameters
    ----------
    table : pandas.DataFrame
        One row per cell (``cell``, ``status``, ``message`` columns).

    Returns
    -------
    status : str
        ``"ok"`` if every cell's status is ``ok``, else ``"incomplete"``.
    message : str
        Empty, or the count of unfinished cells, their statuses and the first one's message.
    """
    bad = table[table["status"] != "ok"]
    if len(bad) == 0:
        return "ok", ""
    first = bad.iloc[0]
    return "incomplete", (f"{len(bad)} cell(s) did not finish (status "
                          f"{', '.join(sorted(set(bad['status'])))}); e.g. cell "
                          f"{int(first['cell'])}: {first['message']}")


class CellStatus:
    """``status`` and ``message`` of a result whose ``table`` has one row per cell."""

    @property
    def status(self) -> str:
        """``"ok"`` if every cell's run finished, else ``"incomplete"`` (see :attr:`message`)."""
        return table_status(self.table)[0]

    @property
    def message(self) -> str:
        """How many cells did not finish and why; empty if every cell did."""
        return table_status(self.table)[1]


@dataclass(frozen=True, eq=False)
class Diagram(CellStatus):
    """A two-parameter ringing-scheme diagram.

    Attributes
    ----------
    table : pandas.DataFrame
        One row per cell, in cell order (x fastest): ``cell``, ``lr`` (m),
        ``torque`` (N m), any swept bell field, then ``scheme`` (one of
        :data:`TABLE_SCHEMES`), ``impacts_per_period``, ``period`` (s),
        ``transient_time`` (s; for ``no_impact`` cells measured on the motor
        zone's crossings), ``max_energy_dissipated`` (J), ``bell_amplitude``,
        ``clapper_amplitude`` (rad), ``periodicity_error``, ``sides`` (e.g.
        ``"+1 -1"``), ``courses`` (``"falling falling"``), ``t_end`` (model time
        reached, s: ``at``, or earlier if the cell stopped early),
        ``stopped_early``, ``status`` (``ok``, a simulation status, or ``error``)
        and ``message``.
    grid : Grid
    judge : str
    at : float
        Judging time, s.
    window : float
        Analysis window, s.
    launch : str
        The launch (its schedule's repr).
    bell : Bell
    early_stop : EarlyStop or None
    stats : dict
        Timings: ``wall`` (s), ``compute`` (s of worker time spent now),
        ``cells_computed``, ``cells_resumed``, ``chunks``.
    """

    table: object
    grid: Grid
    judge: str
    at: float
    window: float
    launch: str
    bell: Bell
    early_stop: EarlyStop | None
    stats: dict = field(default_factory=dict)

    def __len__(self):
        return len(self.table)

    def to_pandas(self):
        """The table (a copy)."""
        return self.table.copy()

    def to_csv(self, path) -> None:
        """Write the table as CSV.

        Parameters
        ----------
        path : str or path-like
            The file to write (overwritten, atomically; units in ``NAME.units.json``).
        """
        write_csv(path, self.table)

    def to_parquet(self, path) -> None:
        """Write the table as Parquet (needs pyarrow).

        Parameters
        ----------
        path : str or path-like
            The file to write (overwritten, atomically).
        """
        write_parquet(path, self.table)

    def schemes(self) -> np.ndarray:
        """The ``scheme`` column as an array of shape ``grid.shape`` (rows: y)."""
        return self.table["scheme"].to_numpy(dtype=object).reshape(self.grid.shape)

    def counts(self) -> dict:
        """Number of cells per scheme (every value of :data:`TABLE_SCHEMES`)."""
        vc = self.table["scheme"].value_counts()
        return {s: int(vc.get(s, 0)) for s in TABLE_SCHEMES}

    @property
    def schedule(self) -> str:
        """Deprecated name of :attr:`launch`."""
        warnings.warn("Diagram.schedule is deprecated; use Diagram.launch", DeprecationWarning,
                      stacklevel=2)
        return self.launch

    @property
    def meta(self) -> dict:
        """JSON-ready description (what :meth:`save` writes to ``diagram.json``)."""
        return {"grid": self.grid.to_dict(), "judge": self.judge, "at": self.at,
                "window": self.window, "launch": self.launch,
                "bell": json_safe(self.bell),
                "early_stop": None if self.early_stop is None else json_safe(self.early_stop),
                "counts": self.counts(), "stats": self.stats}

    def save(self, out_dir, *, stem: str = "diagram") -> list:
        """Write ``stem.csv``, ``stem.json`` and (with pyarrow) ``stem.parquet``.

        Parameters
        ----------
        out_dir : str or path-like
            Output directory (created).
        stem : str
            File name without suffix.

        Returns
        -------
        list of Path
            The paths written.
        """
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        paths = [out / f"{stem}.csv", out / f"{stem}.json"]
        self.to_csv(paths[0])
        # the bell and grid are read back: every digit
        write_json(paths[1], self.meta, indent=1, exact=EXACT_KEYS | {"bell", "grid"})
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            return paths
        paths.append(out / f"{stem}.parquet")
        self.to_parquet(paths[-1])
        return paths


@dataclass(frozen=True, eq=False)
class Diagram1D(Diagram):
    """A one-parameter diagram: a :class:`Diagram` on a one-axis grid, plus its indicators.

    Attributes
    ----------
    indicators : pandas.DataFrame
        Tidy: one row per recorded value, columns ``cell``, the swept
        parameter, ``indicator`` (a key of
        :data:`~bellopt.diagram._cell.INDICATORS`: ``w2_at_phi2_zero``, ``|w2|`` at
        ``phi2 = 0``, rad/s; ``w2_after_impact``, rad/s; ``energy_dissipated``,
        J), ``t`` (s) and ``value``, over the analysis window of each cell.
    """

    indicators: object = None

    def save(self, out_dir, *, stem: str = "diagram_1d") -> list:
        """Write the table as :meth:`Diagram.save` does, and ``stem_indicators.csv``.

        Parameters
        ----------
        out_dir : str or path-like
            Output directory (created).
        stem : str
            File name without suffix.

        Returns
        -------
        list of Path
            The paths written.
        """
        paths = super().save(out_dir, stem=stem)
        p = Path(out_dir) / f"{stem}_indicators.csv"
        write_csv(p, self.indicators)
        return paths + [p]


@dataclass(frozen=True, eq=False)
class DiagramDifference:
    """Cell-by-cell comparison of two diagrams on the same grid.

    Attributes
    ----------
    table : pandas.DataFrame
        ``cell``, the swept parameters, ``scheme_a``, ``scheme_b``, ``changed``.
    a, b : Diagram
    """

    table: object
    a: Diagram
    b: Diagram

    @property
    def n_changed(self) -> int:
        """Number of cells whose scheme differs."""
        return int(self.table["changed"].sum())

    def transitions(self) -> dict:
        """``{(scheme_a, scheme_b): count}`` over the changed cells."""
        ch = self.table[self.table["changed"]]
        return {k: int(v) for k, v in ch.groupby(["scheme_a", "scheme_b"]).size().items()}

    def to_pandas(self):
        """The comparison table (a copy)."""
        return self.table.copy()

    def to_csv(self, path) -> None:
        """Write the comparison table as CSV.

        Parameters
        ----------
        path : str or path-like
            The file to write (overwritten, atomically; units in ``NAME.units.json``).
        """
        write_csv(path, self.table)


def _prepare(grid, judge, at, schedule, bell, early_stop, simulation, classifier, indicators,
             loads=False):
    if judge not in JUDGES:
        raise ParameterError(f"judge must be one of {', '.join(JUDGES)}, got {judge!r}")
    bell = heart_of_lodz() if bell is None else bell
    if not isinstance(bell, Bell):
        raise ParameterError(f"bell must be a Bell, got {type(bell).__name__}")
    if not isinstance(grid, Grid):
        raise ParameterError(f"grid must be a Grid, got {type(grid).__name__}")
    grid.check(bell)
    at = DEFAULT_AT[judge] if at is None else at
    if isinstance(at, bool) or not isinstance(at, (int, float)) or not math.isfinite(at) \
            or at <= 0:
        raise ParameterError(f"at must be a positive number of seconds, got {at!r}")
    classifier = ClassifierOptions() if classifier is None else classifier
    window = classifier.window if classifier.window is not None else DEFAULT_WINDOW[judge]
    if at < window:
        raise ParameterError(f"at = {at:g} s is shorter than the {window:g} s analysis window "
                             f"of judge {judge!r}")
    classifier = dataclasses.replace(classifier, window=window)
    if early_stop is True:
        # Auto: perceived runs (three windows long) end before stopping early pays.
        early_stop = EarlyStop() if judge == "settled" else None
    elif early_stop is False:
        early_stop = None
    if early_stop is not None and not isinstance(early_stop, EarlyStop):
        raise ParameterError(f"early_stop must be an EarlyStop, True/False or None, "
                             f"got {early_stop!r}")
    if simulation is None:
        simulation = dataclasses.replace(DIAGRAM_SIMULATION, record_zero_passages=indicators)
    schedule = as_schedule(schedule, bell=bell)
    spec = CellSpec(bell=bell, grid=grid, judge=judge, at=float(at), window=float(window),
                    schedule=schedule, early_stop=early_stop, simulation=simulation,
                    classifier=classifier, indicators=indicators, loads=bool(loads))
    manifest = {"format": _VERSION, "grid": grid.to_dict(), "judge": judge, "at": float(at),
                "schedule": repr(schedule), "bell": json_safe(bell),
                "early_stop": None if early_stop is None else json_safe(early_stop),
                "simulation": json_safe(simulation), "classifier": json_safe(classifier),
                "indicators": indicators}
    if loads:  # only then: manifests of diagrams without loads stay as they were
        manifest["loads"] = True
    return spec, manifest


def _table(rows, grid):
    import pandas as pd

    params = ["cell", "lr", "torque"] + [n for n in grid.names if n not in ("lr", "torque")]
    extra = list(LOAD_COLUMNS) if rows and LOAD_COLUMNS[0] in rows[0] else []
    df = pd.DataFrame.from_records(rows, columns=params + list(ROW_COLUMNS) + extra)
    df["impacts_per_period"] = df["impacts_per_period"].astype(int)
    df["stopped_early"] = df["stopped_early"].astype(bool)
    return df


def _run(grid, judge, at, schedule, bell, early_stop, simulation, classifier, indicators,
         workers, client, scheduler, out_dir, chunk_size, progress, overwrite, loads=False):
    spec, manifest = _prepare(grid, judge, at, schedule, bell, early_stop, simulation,
                              classifier, indicators, loads)
    rows, stats = run_cells(run_chunk, spec, len(grid), manifest=manifest, out_dir=out_dir,
                            workers=workers, client=client, scheduler=scheduler,
                            chunk_size=chunk_size, progress=progress, overwrite=overwrite)
    return spec, rows, stats


def compute_diagram(grid: Grid | None = None, *, judge: str = "settled", at: float | None = None,
                    launch=None, bell: Bell | None = None, early_stop=True,
                    workers: int | None = None, client=None, scheduler: str | None = None,
                    out_dir=None, chunk_size: int | None = None, progress: bool | None = None,
                    overwrite: bool = False, simulation: SimulationOptions | None = None,
                    classifier: ClassifierOptions | None = None, loads: bool = False,
                    schedule=None) -> Diagram:
    """Two-parameter ringing-scheme diagram: classify every cell, each run from rest.

    Parameters
    ----------
    grid : Grid, optional
        Default: the paper's ``l_r`` (-1.3..0.23 m step 0.01) by ``T``
        (100..625 N m step 12.5) grid. Any two of ``lr``, ``torque`` and the
        :class:`~bellopt.params.Bell` fields may be swept.
    judge : {"settled", "perceived"}
    at : float, optional
        Judging time, s (default 2400 settled, 120 perceived; see the module notes).
    launch : Schedule or str, optional
        The launch (``--launch`` of ``bellopt diagram``): ``"constant"`` (default),
        ``"quadratic"``, a CSV path or a Schedule; ``"best"`` (judge ``"perceived"``):
        each cell launched onto its settled scheme by
        :func:`bellopt.diagram.best.compute_best_diagram` (its defaults;
        ``early_stop``, ``simulation``, ``classifier`` unused).
    bell : Bell, optional
        Default: the reference bell.
    early_stop : EarlyStop, bool or None
        True (default): for judge ``"settled"`` stop a cell once settled
        (``EarlyStop()``); for ``"perceived"`` (runs of three windows, where the
        checks cost more than they save) run every cell to ``at``. An
        ``EarlyStop`` forces it; None/False: run every cell to ``at``.
    workers : int, optional
        Local worker processes (default: all CPUs; 1 runs in this process).
    client : dask.distributed.Client, optional
        Run the chunks on this Dask cluster instead.
    scheduler : str, optional
        Or the address of a Dask scheduler, ``tcp://host:port``.
    out_dir : path, optional
        Write the chunks as they finish, resume a killed run, and write
        ``diagram.csv``, ``diagram.json`` (and ``diagram.parquet``) at the end.
    chunk_size : int, optional
        Cells per chunk (default about n/128, at most 128).
    progress : bool, optional
        Progress bar on stderr (default: when stderr is a terminal).
    overwrite : bool
        Discard chunks of a *different* run found in ``out_dir``.
    simulation : SimulationOptions, optional
        Default: :data:`DIAGRAM_SIMULATION` (rtol 1e-8, max step 0.2 s, no
        ``phi2 = 0`` passages).
    classifier : ClassifierOptions, optional
    loads : bool
        Also give each cell's bearing loads over the judged window: columns
        ``peak_horizontal``, ``peak_vertical`` (N), ``horizontal_factor``,
        ``vertical_factor`` (over the weight), see docs/guide/loads.md.
    schedule : Schedule or str, optional
        Deprecated name of ``launch`` (a ``DeprecationWarning``).

    Returns
    -------
    Diagram

    Raises
    ------
    ParameterError
        Bad grid (empty, reversed, zero step, ``l_r >= L``, ...), judge, ``at``,
        launch or output directory -- all before any cell runs.
    """
    schedule = renamed_keyword(launch, schedule, where="compute_diagram", name="launch",
                               old="schedule")
    grid = Grid() if grid is None else grid
    if isinstance(grid, Grid) and grid.y is None:
        raise ParameterError("compute_diagram needs two axes; use compute_diagram_1d for one")
    if isinstance(schedule, str) and schedule == "best":  # each cell its own launch
        if judge != "perceived":
            raise ParameterError("launch='best' judges at 2 minutes: use judge='perceived'")
        return LAUNCH_DIAGRAMS["best"](grid, at=at, bell=bell, workers=workers, client=client,
                                       scheduler=scheduler, out_dir=out_dir,
                                       chunk_size=chunk_size, progress=progress,
                                       overwrite=overwrite)
    spec, rows, stats = _run(grid, judge, at, schedule, bell, early_stop, simulation,
                             classifier, False, workers, client, scheduler, out_dir, chunk_size,
                             progress, overwrite, loads)
    d = Diagram(table=_table(rows, grid), grid=grid, judge=judge, at=spec.at, window=spec.window,
                launch=repr(spec.schedule), bell=spec.bell, early_stop=spec.early_stop,
                stats=stats)
    if out_dir is not None:
        d.save(out_dir)
    return d


def compute_diagram_1d(axis: Axis = DEFAULT_LR, *, torque: float = 412.5, lr: float = 0.0,
                       judge: str = "settled", at: float | None = None, launch=None,
                       bell: Bell | None = None, early_stop=None, workers: int | None = None,
                       client=None, scheduler: str | None = None, out_dir=None,
                       chunk_size: int | None = None, progress: bool | None = None,
                       overwrite: bool = False, simulation: SimulationOptions | None = None,
                       classifier: ClassifierOptions | None = None,
                       schedule=None) -> Diagram1D:
    """One-parameter diagram: scheme and indicators against one parameter.

    The indicators are those of docs/model.rst, 'Ringing schemes'.

    Each cell runs from rest to ``at`` (default 2400 s: 38 minutes of
    transient, then the 120 s window in which the indicators are recorded).
    Not a bifurcation diagram: nothing is continued from cell to cell.

    Parameters
    ----------
    axis : Axis
        Default ``l_r`` from -1.3 to 0.23 m step 0.01.
    torque : float
        Motor torque ``T`` when ``axis`` is not the torque, N m (default 412.5).
    lr : float
        Yoke offset when ``axis`` is not ``lr``, m.
    early_stop : EarlyStop, bool or None
        Default None: every cell runs the full time, as in the paper.
    judge, at, launch, bell, workers, client, scheduler, out_dir, chunk_size, progress,
    overwrite, simulation, classifier, schedule
        As in :func:`compute_diagram` (``out_dir`` gets ``diagram_1d.csv``,
        ``diagram_1d_indicators.csv``, ``diagram_1d.json``).

    Returns
    -------
    Diagram1D
    """
    import pandas as pd

    schedule = renamed_keyword(launch, schedule, where="compute_diagram_1d", name="launch",
                               old="schedule")
    if not isinstance(axis, Axis):
        raise ParameterError(f"axis must be an Axis, got {type(axis).__name__}")
    grid = Grid(x=axis, y=None, lr=lr, torque=torque)
    spec, rows, stats = _run(grid, judge, at, schedule, bell, early_stop, simulation,
                             classifier, True, workers, client, scheduler, out_dir, chunk_size,
                             progress, overwrite)
    parts = []
    for row in rows:
        for name, (t, v) in row.pop("indicators").items():
            parts.append(pd.DataFrame({"cell": row["cell"], axis.name: row[axis.name],
                                       "indicator": name, "t": np.asarray(t, float),
                                       "value": np.asarray(v, float)}))
    ind = pd.concat(parts, ignore_index=True) if parts else pd.DataFrame(
        columns=["cell", axis.name, "indicator", "t", "value"])
    d = Diagram1D(table=_table(rows, grid), grid=grid, judge=judge, at=spec.at,
                  window=spec.window, launch=repr(spec.schedule), bell=spec.bell,
                  early_stop=spec.early_stop, stats=stats, indicators=ind)
    if out_dir is not None:
        d.save(out_dir)
    return d


def read_diagram(path) -> Diagram:
    """Read a diagram written by :meth:`Diagram.save`.

    With the ``.json`` beside the CSV the full description comes back; with a
    CSV alone the grid is rebuilt from its ``lr``/``torque``/parameter columns.

    Parameters
    ----------
    path : str or path-like
        The diagram's directory or its CSV file.

    Returns
    -------
    Diagram
        A :class:`Diagram1D` for a one-parameter diagram.
    """
    import pandas as pd

    path = Path(path)
    if path.is_dir():
        csv = path / "diagram.csv"
        if not csv.exists() and (path / "diagram_1d.csv").exists():
            csv = path / "diagram_1d.csv"
    else:
        csv = path
    if not csv.is_file():
        raise ParameterError(f"{csv}: no such diagram table")
    try:
        table = pd.read_csv(csv, keep_default_na=False, na_values=[""])
    except (OSError, ValueError) as exc:
        raise ParameterError(f"{csv}: cannot read the diagram table ({exc})") from None
    if "scheme" not in table or "cell" not in table:
        raise ParameterError(f"{csv}: not a diagram table (no 'cell'/'scheme' columns)")
    for col in ("sides", "courses", "message"):
        if col in table:
            table[col] = table[col].fillna("").astype(str)
    meta_path = csv.with_suffix(".json")
    if meta_path.is_file():
        meta = json.loads(meta_path.read_text())
        grid = Grid.from_dict(meta["grid"])
        es = meta.get("early_stop")
        kind, extra = Diagram, {}
        ind = csv.with_name(csv.stem + "_indicators.csv")
        if grid.y is None and ind.is_file():
            kind, extra = Diagram1D, {"indicators": pd.read_csv(ind)}
        return kind(table=table, grid=grid, judge=meta["judge"], at=meta["at"],
                       window=meta["window"], launch=meta.get("launch", meta.get("schedule")),
                       bell=Bell(**meta["bell"]),
                       early_stop=None if es is None else EarlyStop(**es),
                       stats=meta.get("stats", {}), **extra)
    swept = [c for c in table.columns[1:table.columns.get_loc("scheme")]
             if table[c].nunique() > 1]
    if not 1 <= len(swept) <= 2:
        raise ParameterError(f"{csv}: cannot tell the swept parameters (columns {swept})")
    axes = []
    for c in swept:
        v = np.unique(table[c].to_numpy(float))
        step = float(np.min(np.diff(v))) if len(v) > 1 else 1.0
        axes.append(Axis(c, float(v[0]), float(v[-1]), step))
    grid = Grid(x=axes[0], y=axes[1] if len(axes) > 1 else None,
                lr=float(table["lr"].iloc[0]), torque=float(table["torque"].iloc[0]))
    if len(grid) != len(table):
        raise ParameterError(f"{csv}: {len(table)} rows do not fill a {grid.shape} grid")
    return Diagram(table=table, grid=grid, judge="?", at=math.nan, window=math.nan,
                   launch="?", bell=heart_of_lodz(), early_stop=None)


def compare_diagrams(a: Diagram, b: Diagram) -> DiagramDifference:
    """Cell-by-cell scheme comparison of two diagrams on the same grid.

    For example 2 minutes vs 38 minutes, or with vs without a launch.

    Parameters
    ----------
    a, b : Diagram
        The two diagrams.

    Returns
    -------
    DiagramDifference

    Raises
    ------
    ParameterError
        If the two diagrams do not have the same cells.
    """
    names = [n for n in a.grid.names]
    if list(b.grid.names) != names or a.grid.shape != b.grid.shape:
        raise ParameterError(f"the diagrams are on different grids ({a.grid.names} "
                             f"{a.grid.shape} vs {b.grid.names} {b.grid.shape})")
    ta, tb = a.table, b.table
    for n in names:
        if not np.allclose(ta[n].to_numpy(float), tb[n].to_numpy(float), rtol=0, atol=1e-9):
            raise ParameterError(f"the diagrams' {n} values differ; compare diagrams on the "
                                 f"same grid")
    df = ta[["cell"] + names].copy()
    df["scheme_a"] = ta["scheme"].to_numpy()
    df["scheme_b"] = tb["scheme"].to_numpy()
    df["changed"] = df["scheme_a"] != df["scheme_b"]
    return DiagramDifference(table=df, a=a, b=b)
