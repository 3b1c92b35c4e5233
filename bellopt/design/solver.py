"""Solve a design problem end to end: :func:`solve` -> :class:`SolveResult`.

Steps (each reusing what an earlier run of the same inputs left):

1. the settled and the perceived diagram over the design range, widened by a
   robustness window (the chunks live in ``results/NAME/diagrams/`` and resume);
2. candidate designs: cells of the design range whose settled scheme is wanted
   (with several wanted schemes, only yokes that give each of them at some torque);
3. per candidate: the 2-minute scheme, robustness margins, the transient of
   the constant drive (from the diagram) and of the quadratic launch;
4. the best candidates by the objective get the launch comparison and the
   launch optimiser (validated by simulation), and (with launches, or
   ``stability=True``) exact stability margins by continuation and basin
   stability; every candidate gets its cell's coexisting schemes from the
   multistability map (quadratic-launch diagram + hysteresis sweeps); with
   several wanted schemes, cells where one yoke and torque give several of
   them, each with the launch that selects it;
5. the design table (CSV, Markdown), figures and ``summary.json``.

Final files are written to temporary names and renamed, so ``results/NAME/``
never holds a half-written table.
"""
from __future__ import annotations

import hashlib
import json
import math
import platform
import time
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from .. import _interrupt
from .._io import figure_bytes, json_safe, write_atomic, write_csv, write_json
from .._units import unit
from ..continuation.coexistence import SWEEPS
from ..loads.belfry import LOAD_DESIGN_COLUMNS, design_load_columns
from ..params import ParameterError, bell_scale
from ..sim.schedules import QuadraticLaunch
from .problem import OBJECTIVE_TEXT, OBJECTIVES, Problem, ProblemError
from .recommend import DESIGN_RULE, LAUNCH_KINDS, LAUNCH_RULE, LimitsError, rank_designs, recommend_launch
from .table import DESIGN_COLUMNS, DesignTable, robustness_margins

__all__ = ["solve", "SolveResult", "ROBUSTNESS_WINDOW", "robustness_window"]

#: How far the diagram reaches beyond the design range to find the nearest
#: other scheme, for the reference bell: (m, N m). :func:`robustness_window`
#: scales it to a problem's bell.
ROBUSTNESS_WINDOW = (0.05, 50.0)


def robustness_window(bell) -> tuple[float, float]:
    """:data:`ROBUSTNESS_WINDOW` scaled to ``bell``: (m, N m).

    The offset window times the bell's length ratio, the torque window times its
    torque ratio (:func:`bellopt.params.bell_scale`): for a bell similar to the
    reference by ``s``, ``(0.05 s, 50 s^4)``.

    Parameters
    ----------
    bell : Bell

    Returns
    -------
    tuple of float
    """
    sc = bell_scale(bell)
    return ROBUSTNESS_WINDOW[0] * sc.length, ROBUSTNESS_WINDOW[1] * sc.torque


@dataclass(frozen=True)
class SolveResult:
    """What :func:`solve` returns.

    Attributes
    ----------
    status : str
        ``"ok"``, or ``"no_candidates"`` when no cell gives the wanted scheme(s).
    message : str
    problem : Problem
    table : DesignTable
    out_dir : Path
    summary : dict
        The content of ``summary.json``.
    """

    status: str
    message: str
    problem: Problem
    table: DesignTable
    out_dir: Path
    summary: dict


def _axis(name, rng, window, floor, ceil):
    # lazy: import time (a problem loads only the tasks it runs)
    from ..diagram.compute import Axis

    lo = max(floor, rng.lo - window)
    hi = min(ceil, rng.hi + window)
    step = rng.step
    # Keep the design values on the grid: start a whole number of steps below.
    lo = rng.lo - math.floor((rng.lo - lo) / step + 1e-9) * step
    return Axis(name, round(lo, 10), round(hi, 10), step)


def _grid(problem: Problem):
    # lazy: import time (a problem loads only the tasks it runs)
    from ..diagram.compute import Grid

    w_lr, w_T = robustness_window(problem.bell)
    x = _axis("lr", problem.lr, w_lr, -10.0, problem.bell.L - 1e-3)
    y = _axis("torque", problem.torque, w_T, problem.torque.step, 1e6)
    return Grid(x=x, y=y)


def _in_range(values, rng):
    return (values >= rng.lo - 1e-9) & (values <= rng.hi + 1e-9)


def _key(*parts) -> str:
    return hashlib.sha256(json.dumps(parts, sort_keys=True, default=str).encode()).hexdigest()[:16]


#: Older top-level names of the launch and stability entries in a user's ``cache.json``,
#: and the names they are read as: the cache's keys (hashes of the inputs) do not depend on
#: them, so such an entry is still a hit and must read like a fresh one.
_CACHED_NAMES = {"l_r": "lr", "T": "torque", "stability_margin_T": "stability_margin_torque",
                 "margin_T": "margin_torque"}


def _current_names(value):
    """A cache entry with the design table's names (see :data:`_CACHED_NAMES`)."""
    if isinstance(value, dict) and not _CACHED_NAMES.keys().isdisjoint(value):
        return {_CACHED_NAMES.get(k, k): v for k, v in value.items()}
    return value


class _Cache:
    """Results of expensive per-design steps, keyed by their inputs (JSON file)."""

    def __init__(self, path: Path):
        self.path = path
        try:
            self.data = json.loads(path.read_text())
        except (OSError, ValueError):
            self.data = {}
        if not isinstance(self.data, dict):  # not a cache: start afresh
            self.data = {}
        self.data = {k: _current_names(v) for k, v in self.data.items()}
        self.hits = 0

    def get(self, key):
        v = self.data.get(key)
        if v is not None:
            self.hits += 1
        return v

    def put(self, key, value) -> None:
        self.data[key] = value
        write_atomic(self.path, json.dumps(self.data, indent=1, default=float))


def _quadratic_transient(problem: Problem, lr: float, T: float, scheme: str):
    """Transient time (s) and peak amplitude (N m) of the quadratic launch; NaN if not reached."""
    # lazy: import time (a problem loads only the tasks it runs)
    from ..classify import classify
    from ..sim.simulator import simulate

    res = simulate(problem.bell, lr=lr, torque=T, t_end=problem.settled_at,
                   launch=problem.quadratic)
    c = classify(res, judge="settled")
    reached = res.ok and c.scheme == scheme
    return (float(c.transient_time) if reached else math.nan,
            float(problem.quadratic.peak(T, lr)))


def _switch_key(problem: Problem):
    """The drive's zone switch in the cache keys: nothing for a drive without a sensor (as
    before), else its switch and that the launch's gains are fitted."""
    m = problem.motor
    if m.sensor == "none":
        return ()
    return (("zone_switch", m.switch_noise, m.hold_settled, "gains fitted on the corners"),)


def _quad_key(problem: Problem):
    """The quadratic launch in the cache keys (nothing for the reference's, as before)."""
    return () if problem.quadratic == QuadraticLaunch() else (repr(problem.quadratic),)


def _candidates(problem: Problem, settled, perceived):
    """Rows of the design range with a wanted settled scheme."""
    t = settled.table
    inside = _in_range(t["lr"].to_numpy(), problem.lr) & _in_range(t["torque"].to_numpy(),
                                                                     problem.torque)
    cand = t[inside & t["scheme"].isin(problem.schemes)].copy()
    if len(problem.schemes) > 1:
        ok = [lr for lr, g in cand.groupby("lr") if set(problem.schemes) <= set(g["scheme"])]
        cand = cand[cand["lr"].isin(ok)]
    p = perceived.table.set_index("cell")["scheme"]
    cand["scheme_2min"] = cand["cell"].map(p)
    return cand


def _sort(frame, objective: str, after_launches: bool = False):
    col = OBJECTIVES[objective]
    if after_launches and objective == "shortest_launch":
        col = "transient_worst"  # the worst case over the plants, where it was measured
    ascending = objective != "largest_robustness"
    keys, asc = [col], [ascending]
    for ok in ("margin_ok", "belfry_ok"):  # designs that break a limit go last, never first
        if ok in frame.columns:
            keys, asc = [ok] + keys, [False] + asc
    if col != "transient_best":
        keys.append("transient_best")
        asc.append(True)
    return frame.sort_values(keys, ascending=asc, na_position="last", kind="stable")


def solve(problem: Problem, *, results_dir="results", workers: int | None = None,
          progress: bool | None = None, time_limit: float = 60.0, log=None,
          stability: bool | None = None) -> SolveResult:
    """Run a design problem and write ``results_dir/NAME/``.

    Parameters
    ----------
    problem : Problem
        From :func:`bellopt.design.load_problem`.
    results_dir : path
        Parent of the problem's output folder.
    workers : int, optional
        Worker processes for the diagrams (default: all CPUs).
    progress : bool, optional
        Progress bars on stderr (default: when stderr is a terminal).
    time_limit : float
        Per launch optimisation, s.
    log : callable, optional
        ``log(str)`` for progress lines (default: silent).
    stability : bool, optional
        Stability margins (continuation) and basin stability of the best
        ``problem.candidates`` designs; default: when the problem optimises launches.

    Returns
    -------
    SolveResult
    """
    say = log or (lambda msg: None)
    out = Path(results_dir) / problem.name
    out.mkdir(parents=True, exist_ok=True)
    run = _Run(problem=problem, out=out, cache=_Cache(out / "cache.json"), say=say,
               workers=workers, progress=progress)
    grid = _grid(problem)
    settled, perceived = _diagrams(run, grid)
    cmap = _coexistence(run, grid, settled)
    frame, columns = _judge_candidates(run, _candidate_frame(run, settled, perceived, cmap))
    launches = []
    if problem.optimise_launch and len(frame):
        frame, launches = _launch_stage(run, frame, time_limit)
    stability_rows = []
    if (problem.optimise_launch if stability is None else stability) and len(frame):
        stability_rows = _stability_stage(run, frame)
    multi = _multi_scheme(run, cmap) if len(problem.schemes) > 1 else None
    return _finish(run, grid, frame, columns, settled, perceived, cmap, multi, launches,
                   stability_rows)


@dataclass
class _Run:
    """What every stage of :func:`solve` reads: the problem, its output folder and cache,
    the progress line, the diagram workers, and the stage timings it fills in."""

    problem: Problem
    out: Path
    cache: _Cache
    say: object  # say(str)
    workers: int | None
    progress: bool | None
    timings: dict = field(default_factory=dict)


def _diagrams(run: _Run, grid):
    """The settled and the perceived diagram of the design range (resumed where cached)."""
    # lazy: import time (a problem loads only the tasks it runs)
    from ..diagram.compute import compute_diagram

    problem, out, say, timings = run.problem, run.out, run.say, run.timings
    workers, progress = run.workers, run.progress
    diagrams = {}
    for judge, at in (("settled", problem.settled_at), ("perceived", problem.perceived_at)):
        t0 = time.perf_counter()
        say(f"{judge} diagram: {len(grid.x)} x {len(grid.y)} cells, judged at {at:g} s")
        diagrams[judge] = d = compute_diagram(grid, judge=judge, at=at, bell=problem.bell,
                                              workers=workers, out_dir=out / "diagrams" / judge,
                                              progress=progress, overwrite=True)
        timings[f"diagram_{judge}"] = time.perf_counter() - t0
        say(f"{judge} diagram: {_reused(d.stats.get('cells_resumed', 0), len(d))} cells reused "
            f"from {out / 'diagrams' / judge}")
    settled, perceived = diagrams["settled"], diagrams["perceived"]
    return settled, perceived


def _coexistence(run: _Run, grid, settled):
    """The multistability map (quadratic-launch diagram and hysteresis sweeps)."""
    # lazy: import time (a problem loads only the tasks it runs)
    from ..continuation import tables as stab

    problem, out, cache, say, timings = run.problem, run.out, run.cache, run.say, run.timings
    workers, progress = run.workers, run.progress
    t0 = time.perf_counter()
    say("multistability map (quadratic launch diagram and hysteresis sweeps)")
    key = _key("coexistence_sweeps", problem.bell, grid.x.to_dict(), grid.y.to_dict(),
               problem.settled_at)
    sweeps = cache.get(key)
    cmap = stab.grid_coexistence(settled, bell=problem.bell, at=problem.settled_at,
                                 out_dir=out / "diagrams" / "quadratic", workers=workers,
                                 progress=progress, sweeps=sweeps)
    if sweeps is None:
        cache.put(key, {name: cmap.table[f"sweep_{name}"].tolist() for name, _, _ in SWEEPS})
    say(f"multistability map: hysteresis sweeps {'reused' if sweeps else 'computed'}")
    timings["coexistence"] = time.perf_counter() - t0

    return cmap


def _candidate_frame(run: _Run, settled, perceived, cmap):
    """One row per candidate design (the wanted scheme from rest), with its from-rest margins
    and its quadratic launch."""
    import pandas as pd

    problem, cache, say, timings = run.problem, run.cache, run.say, run.timings
    coexist = cmap.table.set_index("cell")["stable_schemes"]
    t0 = time.perf_counter()
    cand = _candidates(problem, settled, perceived)
    say(f"candidates: {len(cand)} design(s) with {' or '.join(problem.schemes)}; quadratic "
        f"launch of each")
    hits0 = cache.hits
    rows = []
    cells = settled.table
    for _, c in cand.iterrows():
        lr, T, scheme = float(c["lr"]), float(c["torque"]), str(c["scheme"])
        m_lr, m_torque, lower = robustness_margins(cells, lr, T, scheme, column="scheme")
        key = _key("quadratic", problem.bell, lr, T, scheme, problem.settled_at,
                   *_quad_key(problem))
        q = cache.get(key)
        if q is None:
            q = _quadratic_transient(problem, lr, T, scheme)
            cache.put(key, list(q))
        rows.append({"lr": lr, "torque": T, "scheme": scheme, "scheme_2min": c["scheme_2min"],
                     "scheme_settled": scheme, "robustness_margin_lr": m_lr,
                     "robustness_margin_torque": m_torque, "margin_is_lower_bound": lower,
                     "stability_margin_torque": math.nan, "stability_margin_lr": math.nan,
                     "stability_margin_is_lower_bound": math.nan,  # 1.0 / 0.0 once computed
                     "coexisting_schemes": coexist.get(int(c["cell"]), ""),
                     "basin_stability": math.nan,
                     "transient_constant": float(c["transient_time"]),
                     "transient_quadratic": q[0], "transient_optimised": math.nan,
                     "max_energy_dissipated": float(c["max_energy_dissipated"]),
                     "peak_motor_torque": q[1] if math.isfinite(q[0]) else T,
                     "recommended_launch": "quadratic" if math.isfinite(q[0]) else "constant",
                     "transient_worst": math.nan, "transient_p95": math.nan,
                     "on_target_2min_share": math.nan,
                     "_launch": "quadratic" if math.isfinite(q[0]) else "constant"})
    timings["candidates"] = time.perf_counter() - t0
    if len(cand):
        say(f"candidates: quadratic launch {_reused(cache.hits - hits0, len(cand))} reused")
    frame = pd.DataFrame(rows, columns=list(DESIGN_COLUMNS) + ["_launch"])
    return frame


def _judge_candidates(run: _Run, frame):
    """Loads, scores, margins and the objective's order; the table's columns."""
    problem, cache, say = run.problem, run.cache, run.say
    columns = list(DESIGN_COLUMNS)
    if problem.wants_loads:
        columns += _add_loads(problem, frame, cache, say)
    steps = (problem.lr.step, problem.torque.step)
    frame["robustness_score"] = np.minimum(frame["robustness_margin_lr"] / steps[0],
                                           frame["robustness_margin_torque"] / steps[1])
    frame["transient_best"] = frame[["transient_constant", "transient_quadratic"]].min(axis=1)
    if any(problem.min_margin):
        columns.append("margin_ok")
        frame["margin_ok"] = _margin_ok(frame, problem.min_margin)
    frame = _sort(frame, problem.objective)

    frame["recommended_why"] = ""
    for k in LAUNCH_KINDS:
        frame[f"worst_{k}"] = math.nan
        if f"transient_{k}" not in frame:
            frame[f"transient_{k}"] = math.nan
    frame["plants_without_target_orbit"] = math.nan
    frame["launch_schemes"] = "not evaluated"  # a word, not "": it must survive a CSV round trip
    for idx in frame.index:  # without replays: the fastest on the nominal bell
        nominal = {k: {"nominal": frame.loc[idx, f"transient_{k}"]}
                   for k in ("constant", "quadratic")}
        rec = recommend_launch(nominal, sensor=problem.motor.sensor)
        frame.loc[idx, "recommended_why"] = rec.reason
    return frame, columns


def _launch_stage(run: _Run, frame, time_limit):
    """Every launch kind compared on the best candidates (optimised, replayed on the plants)."""
    problem, out, cache, say, timings = run.problem, run.out, run.cache, run.say, run.timings
    launches = []
    t0 = time.perf_counter()
    top = frame.head(problem.candidates).index
    for idx in top:
        r = frame.loc[idx]
        lr, T, scheme = float(r["lr"]), float(r["torque"]), str(r["scheme"])
        hits0 = cache.hits
        say(f"launch optimisation at l_r = {lr:g} m, T = {T:g} N m ({scheme})")
        try:
            comp = _launch(problem, lr, T, scheme, cache, time_limit, out, say)
        except ParameterError as exc:  # a value of the problem's that only the launch sees
            where = problem.path.name if problem.path else problem.name
            raise ProblemError(f"{where}: the launch at l_r = {lr:g} m, T = {T:g} N m: "
                               f"{exc}") from None
        say(f"launch optimisation at l_r = {lr:g} m, T = {T:g} N m: "
            f"{'reused' if cache.hits > hits0 else 'computed'} ({comp['status']})")
        launches.append(comp)
        _fill_launches(frame, idx, comp)
    timings["launch_optimisation"] = time.perf_counter() - t0
    frame = _sort(frame, problem.objective, after_launches=True)
    return frame, launches


def _stability_stage(run: _Run, frame) -> list:
    """Stability margins (continuation) and basin stability of the best candidates."""
    # lazy: import time (a problem loads only the tasks it runs)
    from ..continuation import tables as stab

    problem, cache, say, timings = run.problem, run.cache, run.say, run.timings
    stability_rows = []
    t0 = time.perf_counter()
    top = list(frame.head(problem.candidates).index)
    say(f"stability margins and basin stability of {len(top)} design(s)")
    designs = [(float(frame.loc[i, "lr"]), float(frame.loc[i, "torque"]),
                str(frame.loc[i, "scheme"])) for i in top]
    hits0 = cache.hits
    got = stab.stability_for_rows(problem.bell, designs, cache, _key)
    say(f"stability margins: {_reused(cache.hits - hits0, len(designs))} designs "
        "reused")
    for i, g in zip(top, got):
        for col in stab.STABILITY_COLUMNS:
            if col != "coexisting_schemes":
                v = getattr(g, col)
                frame.loc[i, col] = math.nan if v is None else v
        frame.loc[i, "stability_margin_is_lower_bound"] = float(
            g.stability_margin_is_lower_bound)
        stability_rows.append({"lr": float(frame.loc[i, "lr"]),
                               "torque": float(frame.loc[i, "torque"]),
                               "scheme": str(frame.loc[i, "scheme"]), **g.to_dict()})
    timings["stability"] = time.perf_counter() - t0
    return stability_rows


def _multi_scheme(run: _Run, cmap):
    """Designs where two or more wanted schemes are stable, each with its own launch."""
    # lazy: import time (a problem loads only the tasks it runs)
    from ..continuation import tables as stab

    problem, cache, timings = run.problem, run.cache, run.timings
    t0 = time.perf_counter()
    multi = stab.multi_scheme_designs(cmap, problem.bell, problem.schemes, problem.lr,
                                      problem.torque, limit=problem.candidates, cache=cache,
                                      key_fn=_key, t_settle=problem.settled_at)
    timings["multi_scheme"] = time.perf_counter() - t0
    return multi


def _finish(run: _Run, grid, frame, columns, settled, perceived, cmap, multi, launches,
            stability_rows) -> SolveResult:
    """Rank, report, and write the problem's files as one group."""
    problem = run.problem
    frame, ranking, limits_error = _rank(problem, frame)
    table = DesignTable(frame[columns].reset_index(drop=True), problem.objective)
    status, message, n_ok = _verdict(problem, table, limits_error)
    yokes = _yoke_summary(table, problem.schemes) if len(problem.schemes) > 1 else None
    report = _markdown_report(problem, table, message, yokes) + _multi_section(problem, multi)
    # The diagrams' cells, small enough to ship (the report's hover map).
    cells_out = settled.table[["cell", "lr", "torque", "scheme", "transient_time"]].merge(
        perceived.table[["cell", "scheme"]].rename(columns={"scheme": "scheme_2min"}),
        on="cell", how="left")
    judged = table.frame[table.frame["transient_worst"].notna()]
    figures = _all_figures(problem, settled, perceived, table, judged)
    summary = {
        "status": status, "message": message, "problem": problem.name,
        "objective": _objective_text(problem), "sorted_by": OBJECTIVES[problem.objective],
        "schemes": list(problem.schemes),
        "best": table.frame.iloc[0].to_dict() if len(table) and n_ok else None,
        "sensor": problem.motor.sensor, "launch_rule": LAUNCH_RULE,
        "bell": json_safe(problem.bell),  # the drive's fields only where not the reference's
        "bell_sources": problem.bell_sources,
        "bell_deg": _angles_in_degrees(problem.bell),
        "uncertainty": dict(problem.uncertainty.to_dict(), plants=problem.plants,
                            seed=problem.seed),
        "settings": _settings(problem),
        "design_rule": DESIGN_RULE, "design_ranking": ranking,
        "n_candidates": len(table), "launches": launches, "figures": list(figures),
        "grid": {"lr": grid.x.to_dict(), "torque": grid.y.to_dict()},
        "robustness_window": dict(zip(("lr", "torque"), robustness_window(problem.bell))),
        "quadratic_launch": {"D1": problem.quadratic.D1, "D2": problem.quadratic.D2},
        "timings_s": run.timings, "cache_hits": run.cache.hits,
        "stability": stability_rows, "coexistence": cmap.to_dict(),
        "multi_scheme_designs": [] if multi is None else multi.to_dict("records"),
        "provenance": _provenance(problem),
    }
    files = {"design_table.md": report, "diagram_cells.csv": cells_out, **figures}
    if multi is not None:
        files["multi_scheme_designs.csv"] = multi
    if yokes is not None:
        files["yokes.csv"] = yokes
    if len(judged):
        files["pareto_front.csv"] = judged
    _write_group(run.out, table.frame, files, summary)
    return SolveResult(status, message, problem, table, run.out, summary)


def _verdict(problem, table: DesignTable, limits_error) -> tuple[str, str, int]:
    """``(status, message, number of candidates within the limits)`` of a ranked table."""
    status = "ok" if len(table) else "no_candidates"
    message = (f"{len(table)} candidate design(s)" if len(table) else
               f"no cell of the design range gives {' and '.join(problem.schemes)}")
    n_ok = int(_acceptable(table.frame).sum())
    if len(table) and not n_ok:
        status, message = "no_candidates", (f"{len(table)} candidate design(s), none within the "
                                            f"{_limits_text(table.frame)}")
    if limits_error is not None:
        status, message = "limits_not_met", str(limits_error)
    return status, message, n_ok


def _multi_section(problem, multi) -> str:
    """The report's section on multistable cells ("" when the problem has none to look at)."""
    if multi is None:
        return ""
    return ("\n## One yoke, one torque, several schemes\n\nCells where two or more wanted "
            "schemes are stable (multistability map), each reached from rest by its own "
            "launch (hold: the torque hold_torque N m for hold_time s, then T), validated "
            "by simulation.\n\n" + (DesignTable(multi, problem.objective).to_markdown()
                                      if len(multi) else "(none in the design range)\n"))


def _all_figures(problem, settled, perceived, table, judged) -> dict:
    """The problem's figures, name -> PNG bytes (none when the problem asks for none)."""
    if not problem.figures:
        return {}
    figures = _figures(problem, settled, perceived, table)
    if len(judged):
        # lazy: matplotlib (figures only)
        from .plot import plot_pareto

        figures["pareto_front.png"] = figure_bytes(
            plot_pareto(judged, title=f"{problem.name}: candidates over the plants"), dpi=120)
    return figures


def _angles_in_degrees(bell) -> dict:
    """The bell's angles (fields in rad) in degrees, as users measure them."""
    return {f.name: math.degrees(getattr(bell, f.name)) for f in fields(bell)
            if unit(f.name) == "rad"}


def _settings(problem) -> dict:
    """The problem's settings as summary.json records them."""
    return {"settled_at": problem.settled_at, "perceived_at": problem.perceived_at,
            "amax": problem.motor.amax, "amin": problem.motor.amin,
            "braking": problem.motor.braking, "lr": [problem.lr.lo, problem.lr.hi],
            "torque": [problem.torque.lo, problem.torque.hi],
            "candidates": problem.candidates, "weights": problem.weights,
            "limits": problem.limits, "robust_open_loop": problem.robust_open_loop}


def _provenance(problem) -> dict:
    """What produced the results: the versions and the problem's source."""
    import casadi

    # lazy: import time (a problem loads only the tasks it runs)
    from .. import __version__

    return {"bellopt": __version__, "casadi": casadi.__version__,
            "ipopt": _ipopt_version(), "numpy": np.__version__,
            "python": platform.python_version(),
            "problem_file": str(problem.path) if problem.path else None,
            "bell_note": problem.bell_note,
            "problem_source": problem.source}


def _write_group(out, table_frame, files: dict, summary: dict) -> None:
    """Write the final files as one group: an interrupt waits until all are written.

    ``files`` maps a name to its content: a data frame (CSV), text or PNG bytes."""
    with _interrupt.deferred():
        write_csv(out / "design_table.csv", table_frame)
        for name, content in files.items():
            if isinstance(content, (str, bytes)):
                write_atomic(out / name, content)
            else:
                write_csv(out / name, content)
        write_json(out / "summary.json", summary)


def _objective_text(problem) -> str:
    """The objective as the problem file writes it (``minimise launch_time``)."""
    return OBJECTIVE_TEXT.get(problem.objective, problem.objective)


def _reused(n, total) -> str:
    return f"{min(n, total)} of {total}"


def _add_loads(problem: Problem, frame, cache, say) -> list:
    """Add the load columns of every candidate to ``frame`` (in place); their names."""
    say(f"loads of {len(frame)} candidate(s)")
    got_rows = []
    for idx in frame.index:
        lr, T = float(frame.loc[idx, "lr"]), float(frame.loc[idx, "torque"])
        launch = str(frame.loc[idx, "_launch"])
        key = _key("loads-2", problem.bell, lr, T, launch, problem.settled_at, repr(problem.belfry))
        got = cache.get(key)
        if got is None:
            got = design_load_columns(problem.bell, lr, T, at=problem.settled_at,
                                      schedule=problem.quadratic if launch == "quadratic" else None,
                                      belfry=problem.belfry)
            cache.put(key, got)
        got_rows.append(got)
    for col in LOAD_DESIGN_COLUMNS:
        frame[col] = [g[col] for g in got_rows]
    return list(LOAD_DESIGN_COLUMNS)


def _margin_ok(frame, min_margin):
    """True where both from-rest margins reach ``min_margin`` (m, N m). A margin that is a
    lower bound (the grid's edge is nearer than another scheme) and falls short is not
    known to be enough: False."""
    return ((frame["robustness_margin_lr"] >= min_margin[0] - 1e-12)
            & (frame["robustness_margin_torque"] >= min_margin[1] - 1e-9)).astype(bool)


def _acceptable(frame) -> np.ndarray:
    """True (bool array, one per row) for the designs within every limit of the problem
    that every row has a figure for (the ``[belfry]`` limits, the ``[target]`` margins)."""
    ok = np.ones(len(frame), dtype=bool)
    for col in ("belfry_ok", "margin_ok"):
        if col in frame.columns:
            ok &= frame[col].to_numpy(dtype=bool)
    return ok


def _limits_text(frame) -> str:
    parts = [] if "belfry_ok" not in frame.columns else ["[belfry] limits (see belfry_violations)"]
    if "margin_ok" in frame.columns:
        parts.append("[target] margins (see margin_ok)")
        if "belfry_ok" in frame.columns and not (frame["belfry_ok"].astype(bool)
                                                 & frame["margin_ok"].astype(bool)).any():
            parts[-1] += " together"
    return " and ".join(parts)


def _rank(problem, frame):
    """Judge the replayed candidates (:func:`~bellopt.design.recommend.rank_designs`) and put
    the recommended design first. Returns ``(frame, ranking dict, LimitsError or None)``."""

    for col in ("meets_limits", "pareto", "recommended_design"):
        frame[col] = False
    frame["design_score"] = math.nan
    scored = problem.objective == "largest_robustness" or bool(problem.weights)
    try:  # a design outside the belfry limits or the wanted margins is never recommended
        r = rank_designs(frame[_acceptable(frame)], weights=problem.weights,
                         limits=problem.limits, scored=scored)
    except LimitsError as exc:
        return frame, {"status": "limits_not_met", "message": str(exc),
                       "closest": exc.closest, "limits": dict(problem.limits)}, exc
    j = r.frame
    for col in ("meets_limits", "pareto", "design_score", "recommended_design"):
        frame.loc[j.index, col] = j[col]
    if r.recommended is not None:
        frame = frame.loc[[r.recommended] + [i for i in frame.index if i != r.recommended]]
    return frame, r.to_dict(), None


def _fill_launches(frame, idx, comp) -> None:
    """One candidate's launch columns from its comparison entry (see :func:`_launch`)."""
    rob = comp.get("robustness", {})
    nominal = {r["launch"]: r for r in comp.get("launches", [])}
    for k in LAUNCH_KINDS:
        if k in nominal:  # the time to the row's scheme: none where it lands on another
            reached = nominal[k].get("reaches_target", True)
            frame.loc[idx, f"transient_{k}"] = _nan(nominal[k]["transient_time"]) if reached \
                else math.nan
        if k in rob:
            s = rob[k]
            checked = (s.get("n_target_exists", -1) or 0) >= 0 and \
                s.get("worst_target_exists") is not None and "worst_target_exists" in s
            w = s["worst_target_exists"] if checked else s.get("worst")
            frame.loc[idx, f"worst_{k}"] = _inf(w)
    frame.loc[idx, "plants_without_target_orbit"] = max(
        [int(s.get("n_no_target_orbit") or 0) for s in rob.values()] or [0])
    # where schemes coexist, a launch may settle on another one than the row's
    frame.loc[idx, "launch_schemes"] = "; ".join(
        f"{r['launch']} {r.get('scheme_settled') or 'none'}" for r in comp.get("launches", []))
    if comp["status"] == "ok":
        frame.loc[idx, "transient_best"] = min(frame.loc[idx, "transient_best"],
                                               comp["transient_time"])
    rec = comp.get("recommendation")
    if not rec or not rec.get("launch"):
        return
    name = rec["launch"]
    frame.loc[idx, "recommended_launch"] = name
    frame.loc[idx, "recommended_why"] = rec["reason"]
    frame.loc[idx, "_launch"] = name
    if name in nominal and math.isfinite(_nan(nominal[name].get("peak_torque"))):
        frame.loc[idx, "peak_motor_torque"] = float(nominal[name]["peak_torque"])
    stats = rob.get(name)
    if stats:
        w = next(x for x in rec["ranking"] if x["launch"] == name)
        frame.loc[idx, ["transient_worst", "transient_p95", "on_target_2min_share"]] = [
            _inf(w["worst"]), _inf(w["p95"]), stats["on_target_2min_share"]]


def _nan(v):
    """A value from the cache: None is NaN."""
    return math.nan if v is None else float(v)


def _inf(v):
    """A transient from the cache: None (a plant missed the target) is infinite."""
    return math.inf if v is None else float(v)


def _ipopt_version() -> str:
    """IPOPT's version, read off the library CasADi ships (``libipopt.so.X.Y.Z``)."""
    import casadi

    libs = sorted(Path(casadi.__file__).parent.glob("libipopt.so.*.*.*"))
    if libs:
        return libs[-1].name.removeprefix("libipopt.so.")
    return f"unknown (bundled with casadi {casadi.__version__})"


def _extra_launches(problem, lr, T, scheme, nominal, out, say, time_limit):
    """The launch kinds beyond the four of the comparison that the problem asks for.

    Robust open loop (``outputs.robust_open_loop``), the zone-switch launch (a drive
    with a zone switch or an encoder, where bellopt provides it) and the closed loop
    (an encoder); each starts from the nominal optimum. Returns ``(launches, notes)``:
    the :class:`~bellopt.robust.evaluate.Launch` objects and, per kind, why it is
    missing or the file it was written to.
    """
    extra, notes = [], {}
    if not nominal.ok:
        return extra, {"all": f"no nominal optimum to start from ({nominal.status})"}
    stem = out / "launches" / f"lr{lr:+.3f}_T{T:g}"
    stem.parent.mkdir(parents=True, exist_ok=True)
    amin = nominal.settings.amin
    amax = nominal.settings.amax
    if problem.robust_open_loop:
        # lazy: import time (a problem loads only the tasks it runs)
        from ..optimize import optimize_robust_launch
        from ..robust import OpenLoopLaunch

        say(f"robust open-loop launch at l_r = {lr:g} m, T = {T:g} N m")
        rob = optimize_robust_launch(problem.bell, lr=lr, torque=T, target=scheme,
                                     amax=problem.motor.amax, robustness=False,
                                     uncertainty=problem.uncertainty, seed=problem.seed,
                                     time_limit=time_limit, nominal=nominal)
        if rob.ok:
            extra.append(OpenLoopLaunch("robust_open_loop", rob.schedule, lr=lr))
            path = stem.with_name(stem.name + "_robust_schedule.csv")
            rob.schedule.to_csv(path)
            notes["robust_open_loop"] = str(path.relative_to(out))
        else:
            notes["robust_open_loop"] = f"{rob.status}: {rob.message}"
    if problem.motor.sensor != "none":
        say(f"launches of the drive's {problem.motor.sensor} at l_r = {lr:g} m, T = {T:g} N m:"
            " fitting the zone-switch law's gains, building the closed loop")
    for s in _sensor_launches(problem, lr, T, scheme, nominal.schedule, amin, amax):
        if s.launch is None:
            notes[s.kind] = s.message
            continue
        path = stem.with_name(stem.name + s.suffix)
        s.save(path)
        extra.append(s.launch)
        notes[s.kind] = str(path.relative_to(out)) + (f" ({s.message})" if s.message else "")
    return extra, notes


def _sensor_launches(problem: Problem, lr, T, scheme, schedule, amin, amax):
    """The launches of the problem's drive (its sensor, its switch's timing noise and
    hold, ``[motor]``) around ``schedule``: :func:`bellopt.control.for_sensor.sensor_launches`."""
    # lazy: import time (a problem loads only the tasks it runs)
    from ..control.for_sensor import sensor_launches

    m = problem.motor
    return sensor_launches(problem.bell, lr=lr, torque=T, target=scheme, schedule=schedule,
                           amin=amin, amax=amax, sensor=m.sensor,
                           uncertainty=problem.uncertainty, seed=problem.seed,
                           switch_noise=m.switch_noise, hold_settled=m.hold_settled)


def _launch(problem, lr, T, scheme, cache, time_limit, out, say=lambda m: None):
    """The launch comparison (constant, quadratic, energy pumping, optimised and the extra
    kinds of :func:`_extra_launches`) over the plants, cached."""
    kinds = _extra_kinds(problem)
    key = _key("launch", problem.bell, lr, T, scheme, problem.motor, time_limit,
               problem.uncertainty.to_dict(), problem.plants, problem.seed, *_quad_key(problem), kinds,
               *_switch_key(problem))
    hit = cache.get(key)
    if hit is not None:
        return hit
    comp, notes = _compare_at(problem, lr, T, scheme, time_limit, out, say, kinds)
    opt = comp.optimisation
    entry = _launch_entry(problem, lr, T, scheme, comp, notes)
    prefix = out / "launches" / f"lr{lr:+.3f}_T{T:g}"
    sched = prefix.with_name(prefix.name + "_schedule.csv")
    if opt.ok and opt.schedule is not None:
        entry["schedule_file"] = str(sched.relative_to(out))
    figures = _launch_figures(problem, comp, entry, prefix, out)
    # Every launch's pushes on the nominal bell and the per-plant rows, for the report
    # (kept out of summary.json: large).
    pushes = prefix.with_name(prefix.name + "_pushes.csv")
    plants = prefix.with_name(prefix.name + "_plants.csv")
    entry["pushes_file"] = str(pushes.relative_to(out))
    entry["plants_file"] = str(plants.relative_to(out))
    # the schedule, its figures, the tables and the cache entry pointing at them go together
    with _interrupt.deferred():
        pushes.parent.mkdir(parents=True, exist_ok=True)
        if "schedule_file" in entry:
            opt.schedule.to_csv(sched)
        else:  # no launch found: an earlier run's schedule and figure would pass for it
            for stale in (sched, sched.with_suffix(".units.json"),
                          prefix.with_name(prefix.name + "_launches.png")):
                stale.unlink(missing_ok=True)
        for fig_file in figures:
            write_atomic(*fig_file)
        write_csv(pushes, _pushes(comp.rows, T, lr))
        write_csv(plants, comp.robustness.to_pandas())
        cache.put(key, json.loads(json.dumps(json_safe(entry, keep_nan=True))))
    return entry


def _compare_at(problem, lr, T, scheme, time_limit, out, say, kinds):
    """The nominal optimum, the sensor's extra launches and their comparison over the
    plants: ``(LaunchComparison, notes on the extra launches)``."""
    # lazy: import time (a problem loads only the tasks it runs)
    from ..optimize import optimize_launch
    from ..optimize.compare import compare_launches

    nominal = optimize_launch(problem.bell, lr=lr, torque=T, target=scheme,
                              amax=problem.motor.amax, time_limit=time_limit, robustness=False)
    extra, notes = _extra_launches(problem, lr, T, scheme, nominal, out, say, time_limit) if kinds \
        else ([], {})
    comp = compare_launches(problem.bell, lr=lr, torque=T, target=scheme,
                            amax=problem.motor.amax, time_limit=time_limit,
                            t_settle=problem.settled_at, uncertainty=problem.uncertainty,
                            plants=problem.plants, seed=problem.seed, optimised=nominal,
                            extra_launches=extra, quadratic=problem.quadratic)
    return comp, notes


def _launch_entry(problem, lr, T, scheme, comp, notes) -> dict:
    """The cache entry (and summary.json's ``launches`` item) of one comparison."""
    opt = comp.optimisation
    best = {r["launch"]: r for r in comp.rows}.get("optimised", {})
    robustness = {sm.launch: sm.to_dict() for sm in comp.robustness.summaries}
    rec = recommend_launch(robustness, sensor=problem.motor.sensor)
    return {"lr": lr, "torque": T, "scheme": scheme, "status": opt.status, "message": opt.message,
            "transient_time": float(opt.transient_time) if opt.ok else math.nan,
            "peak_torque": float(best.get("peak_torque", math.nan)),
            "launches": [{k: r[k] for k in ("launch", "transient_time", "scheme_2min",
                                            "scheme_settled", "reaches_target", "peak_torque",
                                            "motor_energy")} for r in comp.rows],
            "solver": opt.solver.to_dict(),
            "bound": None if opt.bound is None else opt.bound.to_dict(),
            "validation": None if opt.validation is None else opt.validation.to_dict(),
            "robustness": robustness, "extra_launches": notes,
            "recommendation": rec.to_dict()}


def _launch_figures(problem, comp, entry, prefix, out) -> list:
    """The comparison's figures as ``(path, PNG bytes)``, named in ``entry``."""
    figures = []
    if not problem.figures:
        return figures
    if "schedule_file" in entry:
        try:
            # lazy: import time (a problem loads only the tasks it runs)
            from ..optimize.plot import plot_comparison

            figures.append((prefix.with_name(prefix.name + "_launches.png"),
                            figure_bytes(plot_comparison(comp), dpi=120)))
            entry["figure"] = str(figures[-1][0].relative_to(out))
        except ImportError:
            pass
    if comp.robustness is not None:
        try:
            # lazy: matplotlib (figures only)
            from ..robust.plot import plot_robustness

            figures.append((prefix.with_name(prefix.name + "_robustness.png"),
                            figure_bytes(plot_robustness(comp.robustness), dpi=110)))
            entry["robustness_figure"] = str(figures[-1][0].relative_to(out))
        except ImportError:
            pass
    return figures


def _pushes(rows, T: float, lr: float):
    """The pieces of every launch's nominal schedule, one row per piece (a push of a table).

    Columns ``launch``, ``push`` (1, 2, ...), ``t_start``, ``t_end`` (s) and the amplitude
    at both ends ``amplitude_start``, ``amplitude_end`` (N m); after the last piece the
    drive runs at ``T``.
    """
    import pandas as pd

    out = []
    for r in rows:
        sched = r.get("schedule")
        if sched is None:
            continue
        breaks, coefs = sched.pieces(T, lr)
        for i in range(len(breaks) - 1):
            a, b = float(breaks[i]), float(breaks[i + 1])
            c = coefs[i]
            out.append({"launch": r["launch"], "push": i + 1, "t_start": a, "t_end": b,
                        "amplitude_start": float(c[0] + c[1] * a + c[2] * a * a),
                        "amplitude_end": float(c[0] + c[1] * b + c[2] * b * b)})
    return pd.DataFrame(out, columns=["launch", "push", "t_start", "t_end", "amplitude_start",
                                      "amplitude_end"])


def _extra_kinds(problem) -> tuple:
    """Names of the extra launch kinds the problem asks for (part of the cache key)."""
    # lazy: import time (a problem loads only the tasks it runs)
    from ..control.for_sensor import SENSOR_KINDS

    sensor = problem.motor.sensor
    # a microphone changes the closed loop: its key says so
    mic = "+microphone" if sensor.endswith("microphone") else ""
    return (("robust_open_loop",) if problem.robust_open_loop else ()) + tuple(
        k + mic if k == "closed_loop" else k for k in SENSOR_KINDS[sensor])


def _yoke_summary(table: DesignTable, schemes):
    """One row per yoke of a several-scheme problem: where each scheme lies in torque.

    Columns ``lr`` (m), then per scheme ``torque_min_<s>``, ``torque_max_<s>`` (N m) and
    ``cells_<s>``; in the order the yokes first appear in the sorted table.
    """
    import pandas as pd

    f = table.frame
    rows = []
    for lr in dict.fromkeys(f["lr"]):
        g = f[f["lr"] == lr]
        row = {"lr": lr}
        for s in schemes:
            T = g.loc[g["scheme"] == s, "torque"]
            row.update({f"torque_min_{s}": T.min(), f"torque_max_{s}": T.max(),
                        f"cells_{s}": len(T)})
        rows.append(row)
    return pd.DataFrame(rows)


def _markdown_report(problem: Problem, table: DesignTable, message: str, yokes=None) -> str:
    head = [f"# {problem.name}", "", problem.description, "",
            f"Bell: {problem.bell.name}; wanted: {', '.join(problem.schemes)}; objective: "
            f"{_objective_text(problem)} (sorted by {OBJECTIVES[problem.objective]}). "
            f"{message}.", "",
            *([f"Bell: {problem.bell_note}.", ""] if problem.bell_note else []),
            f"Drive sensor: {problem.motor.sensor}. recommended_launch: the best worst case "
            "over the sampled plants among the launches this drive can run (the rule: "
            "summary.json, launch_rule); the first row is the recommended design "
            "(design_rule).", "",
            "Units: lr m, torque N m, margins m and N m (a margin marked as lower bound found no "
            "other scheme within the diagram), transient times s, energy J.", ""]
    text = "\n".join(head) + (table.to_markdown() if len(table) else "(no candidate)\n")
    if yokes is not None and len(yokes):
        text += ("\n## Yokes that give every wanted scheme\n\nThe torque range (N m) of each "
                 "scheme at each yoke offset (m); switch schemes by the motor torque.\n\n"
                 + DesignTable(yokes, problem.objective).to_markdown())
    return text


def _figures(problem, settled, perceived, table):
    """The two diagram figures, rendered: ``{file name: PNG bytes}``."""
    # lazy: import time (a problem loads only the tasks it runs)
    from ..diagram.plot import plot_diagram

    files = {}
    for name, d in (("diagram_settled.png", settled), ("diagram_perceived.png", perceived)):
        fig = plot_diagram(d, title=f"{problem.name}: {d.judge} at {d.at:g} s")
        ax = fig.axes[0]
        if len(table):
            f = table.frame
            ax.plot(f["lr"], f["torque"], "o", mfc="none", mec="magenta", ms=7, mew=1.5,
                    label="candidates")
            ax.plot(f["lr"].iloc[:1], f["torque"].iloc[:1], "*", color="magenta", ms=16,
                    label="best")
        files[name] = figure_bytes(fig, dpi=120)
    return files
