"""One cell of a diagram: simulate from rest, stop early once settled, classify.

This module is what the worker processes run. :class:`CellSpec` holds
everything a cell needs except its grid index (it is pickled once per chunk
of cells); :func:`run_chunk` runs a list of cells and returns one row (a
plain dict) per cell. A cell that raises is recorded as a row with status
``"error"`` and the exception's message, and the chunk goes on.

Early stop
----------
A cell judged at ``at`` seconds is classified over the analysis window
``[at - W, at]``. Once the drive is constant (after the schedule's last
breakpoint) the motion is autonomous, so if a whole window is already
periodic -- every reference event (impact, stick, or the bell's turning
point) repeats the same-phase event of the last period to within
``EarlyStop.tol`` of the amplitude scale -- the cell has reached its attractor
and running on only repeats it. The cell then stops and the *same*
classifier, with the same judge and window length, is applied to the last
``W`` seconds before the stop instead of ``[at - W, at]``.

The test is the classifier's own settled test: it must find a period with a
periodicity error of at most ``EarlyStop.tol`` (1e-5 by default, 100 times
tighter than the classifier's 1e-3). Checks run every ``W / 2`` seconds of
model time; a cheap look at the last two periods of the (lightly logged) run
comes first, and only when it passes is the next window logged in full and
tested. Agreement with full runs is tested (``tests/diagram/test_diagram_earlystop.py``)
and measured by ``benchmarks/bench_diagram.py``.

Logging
-------
Turning points (and, for one-parameter diagrams, ``phi2 = 0`` passages) are
logged only over the windows that are analysed
(:meth:`~bellopt.sim.Simulator.set_recording`); elsewhere the log holds
only the events that change the dynamics, which makes a run about 15 % faster (and changes
nothing else: recorded passages do not alter the steps).
"""
from __future__ import annotations

import functools
import math
import time
import traceback
from dataclasses import dataclass, replace

import numpy as np
from numba import njit

from ..classify import ClassifierOptions, EventWindow, _analyse, classify
from ..loads import loads, window_peaks
from ..params import Bell
from ..sim.events import EVENT_CODE, EVENT_KINDS
from ..sim.schedules import Schedule
from ..sim.simulator import SimulationOptions, Simulator

__all__ = ["EarlyStop", "CellSpec", "run_cell", "run_chunk", "INDICATORS", "ROW_COLUMNS",
           "LOAD_COLUMNS", "LOAD_SAMPLE_RATE"]

#: The three indicators of docs/model.rst, 'Ringing schemes' recorded by a one-parameter diagram.
INDICATORS = {
    "w2_at_phi2_zero": "|w2| when the clapper passes phi2 = 0, rad/s",
    "w2_after_impact": "w2 just after an impact, rad/s",
    "energy_dissipated": "energy dissipated at an impact, J",
}

#: Columns of a cell's row after the grid's parameter columns, in table order.
ROW_COLUMNS = ("scheme", "impacts_per_period", "period", "transient_time",
               "max_energy_dissipated", "bell_amplitude", "clapper_amplitude",
               "periodicity_error", "sides", "courses", "t_end", "stopped_early",
               "status", "message")

#: Columns a diagram with loads adds (docs/guide/loads.md): peak |H| and peak V over the
#: judged window, N, and the same divided by the weight (M + m) g.
LOAD_COLUMNS = ("peak_horizontal", "peak_vertical", "horizontal_factor", "vertical_factor")
#: Dense samples per second over the judged window of a cell with loads (with the states
#: at every event, where the forces jump, they give the peaks).
LOAD_SAMPLE_RATE = 100.0

_IMPACTS = (EVENT_CODE["impact"], EVENT_CODE["stick"])
_ZERO = EVENT_CODE["clapper_zero"]


@dataclass(frozen=True)
class EarlyStop:
    """When a cell may stop before ``at`` (see the module notes).

    Attributes
    ----------
    tol : float
        Largest deviation of the window's events from its last period,
        relative to the amplitude scale (as ``ClassifierOptions.settled_tol``).
    every : float or None
        Model time between checks, s; default (None): half the analysis window.
    """

    tol: float = 1e-5
    every: float | None = None

    def __post_init__(self):
        if not (isinstance(self.tol, (int, float)) and 0 < self.tol < 1):
            raise ValueError(f"EarlyStop.tol must lie in (0, 1), got {self.tol!r}")
        if self.every is not None and not (isinstance(self.every, (int, float))
                                           and 0 < self.every < math.inf):
            raise ValueError(f"EarlyStop.every must be a positive number of seconds, "
                             f"got {self.every!r}")


@dataclass(frozen=True)
class CellSpec:
    """Everything a cell needs but its index.

    Attributes
    ----------
    bell : Bell
        Bell of every cell (swept bell fields replaced per cell).
    grid : Grid
    judge : {"settled", "perceived"}
    at : float
        Model time at which the scheme is judged, s.
    window : float
        Analysis window, s (the last ``window`` seconds before ``at``).
    schedule : Schedule
    early_stop : EarlyStop or None
        None: always simulate to ``at``.
    simulation : SimulationOptions
        Its ``record_turns``, ``record_zero_passages`` say what to log in the
        analysed windows (outside them neither is logged).
    classifier : ClassifierOptions
        Its ``window`` is ``window``; also used (judge settled) for the early-stop test.
    indicators : bool
        Also return the indicators (docs/model.rst, 'Ringing schemes') over the window (one-parameter
        diagrams; needs ``simulation.record_zero_passages``).
    loads : bool
        Also return the bearing loads over the window (:data:`LOAD_COLUMNS`).
    """

    bell: Bell
    grid: object
    judge: str
    at: float
    window: float
    schedule: Schedule
    early_stop: EarlyStop | None
    simulation: SimulationOptions
    classifier: ClassifierOptions
    indicators: bool = False
    loads: bool = False


@njit(cache=True)
def _pretest(kind, side, xb, tol, max_n, stick, impact, section):
    """Compiled body of :func:`_maybe_periodic` (arrays of an event log)."""
    n_all = kind.shape[0]
    has_stick = False
    has_impact = False
    for i in range(n_all):
        if kind[i] == stick:
            has_stick = True
        elif kind[i] == impact:
            has_impact = True
    idx = np.empty(n_all, np.int64)
    m = 0
    for i in range(n_all):
        k = kind[i]
        if has_stick:
            ok = k == stick
        elif has_impact:
            ok = k == impact or k == stick
        else:
            ok = False
            for s in section:
                if k == s:
                    ok = True
        if ok:
            idx[m] = i
            m += 1
    if m == 0:
        return False
    scale = 1e-12
    for i in range(n_all):
        scale = max(scale, abs(xb[i, 0]))
    for q in range(m):
        scale = max(scale, abs(xb[idx[q], 2]), abs(xb[idx[q], 3]))
    lim = tol * scale
    for n in range(1, max_n + 1):
        if m < 3 * n + 1:
            break
        good = True
        for j in range(n):
            a = idx[m - 1 - j]
            b = idx[m - 1 - j - n]
            if side[a] != side[b] or kind[a] != kind[b]:
                good = False
                break
            for c in range(4):
                d = xb[a, c] - xb[b, c]
                if c < 2:  # angles modulo 2 pi
                    d = (d + math.pi) % (2.0 * math.pi) - math.pi
                if abs(d) > lim:
                    good = False
                    break
            if not good:
                break
        if good:
            return True
    return False


_SECTION = np.array([EVENT_CODE[k] for k in ("zone_enter", "zone_exit", "motor_reverse",
                                                     "bell_turn")], dtype=np.int64)


def _maybe_periodic(ev, tol: float, max_n: int) -> bool:
    """Cheap pre-test on a window logged without turning points: do the last two
    periods of events agree (side, kind and state before the event, to ``tol``
    of the amplitude scale) for some n? The events are the sticks, else the
    impacts, else the motor's zone crossings and reversals (a Poincare section
    that every swing crosses)."""
    return bool(_pretest(ev.kind, ev.side, ev.x_before, float(tol), int(max_n),
                         EVENT_CODE["stick"], EVENT_CODE["impact"], _SECTION))


def _settled(sim: Simulator, spec: CellSpec) -> bool:
    """True if the settled classifier finds the last window periodic with an error
    of at most ``spec.early_stop.tol``."""
    c = classify(EventWindow(sim.events_since(sim.t - spec.window), sim.t), judge="settled",
                 options=spec.classifier)
    found = c.impacts_per_period > 0 or (c.scheme == "no_impact" and math.isfinite(c.period))
    return found and c.periodicity_error <= spec.early_stop.tol


@functools.lru_cache(maxsize=16)
def _quiet(opts: SimulationOptions) -> SimulationOptions:
    """``opts`` logging neither turning points nor passages (made once per options:
    ``replace`` and its checks cost about 10 us, a tenth of a perceived cell's Python)."""
    return replace(opts, record_turns=False, record_zero_passages=False)


def _cell_parameters(spec: CellSpec, values: dict):
    vals = dict(values)
    lr, torque = vals.pop("lr"), vals.pop("torque")
    bell = spec.bell.replace(**vals) if vals else spec.bell
    return bell, lr, torque


def _run(spec: CellSpec, bell, lr, torque, keep=None):
    """Simulate one cell; returns ``(result, stopped_early)``.

    The turning points and ``phi2 = 0`` passages (as ``spec.simulation`` asks)
    are logged only over windows that are analysed: the final window and the
    window that confirms an early stop. Elsewhere only the events that change
    the dynamics are logged, which is faster. With ``spec.loads``, ``keep`` (a dict)
    receives the run (``"sim"``) and a copy of it at the start of the analysed window
    (``"probe"``), for :func:`_load_columns`.
    """
    opts = spec.simulation
    record = dict(turns=opts.record_turns, zero_passages=opts.record_zero_passages)
    sim = Simulator(bell, lr=lr, torque=torque, launch=spec.schedule, options=_quiet(opts))
    W, at = spec.window, spec.at
    rec_from = None  # time from which the run is being recorded
    es = spec.early_stop
    if es is not None:
        breaks, _ = spec.schedule.pieces(torque, lr)
        every = es.every if es.every is not None else W / 2
        t = float(breaks[-1]) + W
        while t + W < at - 1e-9:
            if sim.advance(t) != "ok":
                break
            if rec_from is not None:  # [t - W, t] is fully recorded: the real test
                if _settled(sim, spec):
                    if keep is not None:
                        keep["sim"] = sim
                    return sim.result(), True
                sim.set_recording(turns=False, zero_passages=False)
                rec_from = None
            elif _maybe_periodic(sim.events_since(t - W), es.tol,
                                 spec.classifier.max_impacts_per_period):
                sim.set_recording(**record)
                _keep_probe(sim, spec, keep)
                rec_from = t
                t += W
                continue
            t += every
    if rec_from is None or rec_from > at - W:
        sim.advance(at - W)
        sim.set_recording(**record)
        _keep_probe(sim, spec, keep)
    if keep is not None:
        keep["sim"] = sim
    sim.advance(at)
    return sim.result(), False


def _keep_probe(sim: Simulator, spec: CellSpec, keep) -> None:
    """With loads: a copy of the run at the start of the window about to be analysed."""
    if spec.loads and keep is not None:
        keep["probe"] = sim.fork()


def _load_columns(res, c, keep, spec: CellSpec) -> dict:
    """Peak loads over the judged window.

    A settled window repeats one period (to the classifier's tolerance), so the run is
    continued for one period with dense samples (about 1 % of a run); any other window
    is re-run from the copy taken at its start, with samples over all of it.
    """
    rate = LOAD_SAMPLE_RATE
    if spec.judge == "settled" and math.isfinite(c.period) and c.period > 0:
        t0, t1 = res.t, res.t + c.period
        sim = keep["sim"]
    else:
        t0, t1 = res.t - spec.window, res.t
        sim = keep["probe"]
    n = int(math.floor((t1 - t0) * rate + 1e-9)) + 1
    run = sim.fork(sample_t=t0 + np.arange(n) / rate)
    run.advance(t1)
    ld = loads(run.result(), events_from=t0)
    pk = window_peaks(ld, t0, t1)
    return {"peak_horizontal": pk["peak_horizontal"], "peak_vertical": pk["peak_vertical"],
            "horizontal_factor": pk["peak_horizontal"] / ld.weight,
            "vertical_factor": pk["peak_vertical"] / ld.weight}


# Kind codes of the log _section_transient analyses: impacts and sticks as they are, the
# motor zone's crossings and reversals as turning points of the bell, the rest ignored.
_AS_SECTION = np.full(len(EVENT_KINDS), -1, dtype=np.int64)
for _k in _IMPACTS:
    _AS_SECTION[_k] = _k
_AS_SECTION[_SECTION[:3]] = EVENT_CODE["bell_turn"]


def _section_transient(res, spec: CellSpec) -> float:
    """Transient time of a motion without impacts, measured on the motor zone's
    crossings and reversals (always logged) instead of the bell's turning points
    (logged only in the analysed windows): the classifier's
    :func:`~bellopt.classify.transient_time` applied to the impacts and those
    events, the latter counted as turning points (the rest of the log ignored)."""
    return _analyse(res, "settled", spec.classifier, kind=_AS_SECTION[res.events.kind]
                    ).transient_time


def _indicators(res, window: float) -> dict:
    ev = res.events.window(res.t - window, res.t)
    zero = ev.kind == _ZERO
    imp = np.isin(ev.kind, _IMPACTS)
    return {"w2_at_phi2_zero": (ev.t[zero], np.abs(ev.x_before[zero, 3])),
            "w2_after_impact": (ev.t[imp], ev.x_after[imp, 3]),
            "energy_dissipated": (ev.t[imp], ev.energy_dissipated[imp])}


def run_cell(spec: CellSpec, i: int) -> dict:
    """Row of cell ``i``: its parameters, classification and run status.

    Returns
    -------
    dict
        ``cell`` and the grid's parameter columns, then :data:`ROW_COLUMNS`;
        with ``spec.indicators`` also ``"indicators"``: ``{name: (t, value)}``
        lists over the analysis window. Never raises for a failing cell: an
        exception becomes ``status = "error"``, ``scheme = "failed"``.
    """
    row = {"cell": int(i)}
    values = spec.grid.cell(i)
    row.update(values)
    try:
        bell, lr, torque = _cell_parameters(spec, values)
        keep = {} if spec.loads else None
        res, stopped = (_run(spec, bell, lr, torque, keep) if spec.loads
                        else _run(spec, bell, lr, torque))
        c = classify(res, judge=spec.judge, options=spec.classifier)
        t_tr = c.transient_time
        if c.scheme == "no_impact":
            t_tr = _section_transient(res, spec)
    except Exception as exc:  # noqa: BLE001 -- a failing cell must not stop the run
        tb = traceback.extract_tb(exc.__traceback__)
        where = f" (at {tb[-1].filename.rsplit('/', 1)[-1]}:{tb[-1].lineno})" if tb else ""
        row.update({k: math.nan for k in ROW_COLUMNS})
        row.update(scheme="failed", impacts_per_period=0, sides="", courses="",
                   stopped_early=False, status="error",
                   message=f"{type(exc).__name__}: {exc}{where}")
        if spec.indicators:
            row["indicators"] = {k: ([], []) for k in INDICATORS}
        if spec.loads:
            row.update({k: math.nan for k in LOAD_COLUMNS})
        return row
    row.update(scheme=c.scheme, impacts_per_period=int(c.impacts_per_period),
               period=float(c.period), transient_time=float(t_tr),
               max_energy_dissipated=float(c.max_energy_dissipated),
               bell_amplitude=float(c.bell_amplitude),
               clapper_amplitude=float(c.clapper_amplitude),
               periodicity_error=float(c.periodicity_error),
               sides=" ".join(f"{s:+d}" for s in c.sides), courses=" ".join(c.courses),
               t_end=float(res.t), stopped_early=bool(stopped), status=res.status,
               message=c.message if res.status == "ok" else res.message)
    if spec.indicators:
        row["indicators"] = {k: (t.tolist(), v.tolist())
                             for k, (t, v) in _indicators(res, spec.window).items()}
    if spec.loads:
        try:
            row.update(_load_columns(res, c, keep, spec))
        except Exception as exc:  # noqa: BLE001 -- a cell whose loads fail is a row with its status
            row.update({k: math.nan for k in LOAD_COLUMNS})
            row.update(status="error", message=f"loads: {type(exc).__name__}: {exc}")
    return row


def run_chunk(spec: CellSpec, cells) -> tuple:
    """Rows of ``cells`` (grid indices) and the wall time spent, s."""
    start = time.perf_counter()
    rows = [run_cell(spec, int(i)) for i in cells]
    return rows, time.perf_counter() - start
