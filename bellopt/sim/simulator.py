"""Forward simulation of the hybrid bell model: :func:`simulate`.

The work is done by a compiled kernel (``bellopt.sim._kernel``) whose equations
are generated from the CasADi model; this module validates the input, drives
the kernel in chunks (so the event log can grow without bound) and packs the
output into a :class:`SimulationResult`.
"""
from __future__ import annotations

import copy
import functools
import math
import sys
import time
from dataclasses import dataclass, field

import numpy as np

from ..params import REFERENCE_TORQUE, Bell, ParameterError, heart_of_lodz, renamed_keyword
from . import _kernel as K
from .events import CONTACT_KINDS, EVENT_KINDS, EventLog
from .schedules import Schedule, as_schedule

__all__ = ["simulate", "Simulator", "SimulationResult", "SimulationOptions", "NO_PASSAGES", "LEAN"]

_STATUS = {K.DONE: "ok", K.EVENT_RATE: "event_rate_exceeded",
           K.STEP_TOO_SMALL: "step_too_small", K.NONFINITE: "nonfinite"}
_MESSAGES = {
    "ok": "reached t_end",
    "event_rate_exceeded": "more than max_event_rate events within one second of model time "
                           "(a chattering or Zeno motion the sticking rule did not catch)",
    "step_too_small": "the step size fell below the round-off limit",
    "nonfinite": "the state became NaN or infinite",
}


@dataclass(frozen=True)
class SimulationOptions:
    """Numerical options of :func:`simulate` (all have safe defaults).

    Attributes
    ----------
    rtol, atol : float
        DOP853 error tolerances (relative; absolute in rad and rad/s).
    max_step : float
        Largest step, s; bounds the chance of missing a double crossing inside a step.
    stick_speed : float
        rad/s. An impact whose rebound relative speed ``|w2 - w1|`` is below
        this ends a Zeno bounce sequence: if the contact torque is then
        pressing, the clapper sticks (plastic impact). With ``k = 0.05`` each
        bounce keeps ``sqrt(k) = 0.22`` of the speed, so the skipped bounces
        last less than about ``2.6 stick_speed / |relative acceleration|`` s.
    max_event_rate : float
        Events per second of model time beyond which the run stops with
        status ``event_rate_exceeded``.
    event_tol : float
        Width of the final bracket of an event time, s.
    record_turns, record_zero_passages : bool
        Log the bell's and clapper's turning points (amplitudes) and the
        clapper's passages through ``phi2 = 0``. They cost time (about 20 %
        of a run) and change nothing else: the steps go on through them, so
        the motion and the other events are the same, bit for bit.
    """

    rtol: float = 1e-10
    atol: float = 1e-12
    max_step: float = 0.1
    stick_speed: float = 1e-4
    max_event_rate: float = 2000.0
    event_tol: float = 1e-12
    record_turns: bool = True
    record_zero_passages: bool = True

    def __post_init__(self):
        for name in ("rtol", "atol", "max_step", "stick_speed", "max_event_rate", "event_tol"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
                raise ParameterError(f"SimulationOptions.{name} must be a positive number, got {v!r}")


#: Default options without the clapper's zero passages: what the classifier reads (it needs
#: the bell's turning points to tell no_impact motion), with less to log.
NO_PASSAGES = SimulationOptions(record_zero_passages=False)
#: Default options logging neither turning points nor zero passages: for runs whose
#: contacts and zone events are all that is read. Neither changes the motion.
LEAN = SimulationOptions(record_turns=False, record_zero_passages=False)


@dataclass(frozen=True)
class SimulationResult:
    """What :func:`simulate` returns.

    Attributes
    ----------
    status : str
        ``"ok"`` or why the run stopped early (see ``message``).
    message : str
    t : float
        Time reached, s.
    x : ndarray, shape (4,)
        Final state ``(phi1, phi2, w1, w2)``.
    events : EventLog
        Every transition, in time order.
    sample_t : ndarray, shape (n,)
        Times of the dense samples, s (empty unless asked for).
    sample_x : ndarray, shape (n, 4)
    bell : Bell
    lr, torque : float
        Yoke offset (m) and nominal motor torque (N m).
    schedule : Schedule
    x0 : ndarray, shape (4,)
        Initial state, rad and rad/s.
    options : SimulationOptions
        The numerical options used.
    stats : dict
        ``n_steps``, ``n_rejected``, ``wall_time`` (s).
    """

    status: str
    message: str
    t: float
    x: np.ndarray
    events: EventLog
    sample_t: np.ndarray
    sample_x: np.ndarray
    bell: Bell
    lr: float
    torque: float
    schedule: Schedule
    x0: np.ndarray
    options: SimulationOptions
    stats: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """True if the run reached ``t_end``."""
        return self.status == "ok"

    @property
    def impacts(self) -> EventLog:
        """Impacts, sticks included (a stick is the impact that ends a bounce sequence)."""
        return self.events.select(*CONTACT_KINDS)

    @property
    def clapper_zero_passages(self) -> EventLog:
        """Passages of the clapper through ``phi2 = 0``; ``x_before[:, 3]`` is ``w2``."""
        return self.events.select("clapper_zero")

    def to_pandas(self):
        """The event log as a DataFrame (see :meth:`EventLog.to_pandas`)."""
        return self.events.to_pandas()

    def samples_to_pandas(self):
        """Dense samples: columns ``t, phi1, phi2, w1, w2``."""
        import pandas as pd

        return pd.DataFrame({"t": self.sample_t, "phi1": self.sample_x[:, 0],
                             "phi2": self.sample_x[:, 1], "w1": self.sample_x[:, 2],
                             "w2": self.sample_x[:, 3]})

    def to_dict(self) -> dict:
        """JSON-ready summary: status, impacts, stick count, final state."""
        imp = self.impacts
        return {
            "status": self.status,
            "message": self.message,
            "t": self.t,
            "lr": self.lr,
            "torque": self.torque,
            "schedule": self.schedule.name,
            "impacts": [
                {"t": float(imp.t[i]), "side": int(imp.side[i]),
                 "kind": EVENT_KINDS[imp.kind[i]],
                 "phi1": float(imp.x_before[i, 0]), "phi2": float(imp.x_before[i, 1]),
                 "w1_before": float(imp.x_before[i, 2]), "w2_before": float(imp.x_before[i, 3]),
                 "w1_after": float(imp.x_after[i, 2]), "w2_after": float(imp.x_after[i, 3]),
                 "energy_dissipated": float(imp.energy_dissipated[i])}
                for i in range(len(imp))],
            "sticks": self.events.count("stick"),
            "releases": self.events.count("release"),
            "final_state": [float(v) for v in self.x],
            "stats": self.stats,
        }


def kernel_cached() -> bool:
    """True if the simulator's compiled kernel is loaded or in numba's cache (False: the
    next run compiles it, 2.5-4 min of one core)."""
    try:
        return bool(K.run.signatures) or bool(K.run._cache._cache_file._load_index())
    except Exception:  # numba's cache internals moved: say nothing rather than guess
        return True


@functools.cache
def _note_compiling() -> None:
    """Say once, on a terminal, that this run compiles the simulator (a cold numba cache)."""
    if not kernel_cached() and sys.stderr.isatty():
        print("bellopt: compiling the simulator and classifier (numba), once after installing; "
              "later runs load them from the cache", file=sys.stderr, flush=True)


def _check_x0(x0, bell: Bell) -> np.ndarray:
    if x0 is None:
        return np.zeros(4)
    try:
        x = np.array(x0, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ParameterError(f"x0 must be 4 numbers (phi1, phi2, w1, w2), got {x0!r}") from None
    if x.shape != (4,) or not np.all(np.isfinite(x)):
        raise ParameterError(f"x0 must be 4 finite numbers (phi1, phi2, w1, w2), got {x0!r}")
    if abs(x[1] - x[0]) > bell.alpha:
        raise ParameterError(f"x0 puts the clapper through the bell: |phi2 - phi1| = "
                             f"{abs(x[1] - x[0]):.6g} > alpha = {bell.alpha:.6g} rad")
    return x


class Simulator:
    """A run of the hybrid model that can be advanced in stages.

    :func:`simulate` is the one-call interface; this class is for callers that
    look at the motion while it runs (e.g. to stop a diagram cell once it has
    provably settled).

    Parameters
    ----------
    bell : Bell, optional
        Default: the reference bell.
    lr : float
        Yoke offset ``l_r``, m.
    torque : float
        Nominal motor torque ``T``, N m.
    launch : Schedule, str or None
        The launch: an amplitude schedule (see :func:`~bellopt.sim.as_schedule`);
        default constant ``T``.
    x0 : array_like, shape (4,), optional
        Initial state ``(phi1, phi2, w1, w2)``, rad and rad/s; default rest.
    sample_t : array_like, optional
        Times of dense samples, s, sorted.
    options : SimulationOptions, optional
    schedule : Schedule, str or None
        Deprecated name of ``launch``.
    """

    def __init__(self, bell=None, *, lr=0.0, torque=REFERENCE_TORQUE, launch=None, x0=None,
                 sample_t=None, options=None, schedule=None):
        launch = renamed_keyword(launch, schedule, where="Simulator", name="launch", old="schedule")
        bell = heart_of_lodz() if bell is None else bell
        if not isinstance(bell, Bell):
            raise ParameterError(f"bell must be a Bell, got {type(bell).__name__}")
        self.options = options = SimulationOptions() if options is None else options
        self.bell, self.p = bell, bell.vector(lr)
        self.lr = float(lr)
        try:
            self.torque = float(torque)
        except (TypeError, ValueError):
            raise ParameterError(f"torque must be a number, got {torque!r}") from None
        if not np.isfinite(self.torque):
            raise ParameterError(f"torque must be finite, got {torque!r}")
        self.schedule = as_schedule(launch, bell=bell)
        breaks, coefs = self.schedule.pieces(self.torque, lr)
        self._breaks = np.ascontiguousarray(breaks, dtype=float)
        self._coefs = np.ascontiguousarray(coefs, dtype=float)
        self.x0 = _check_x0(x0, bell).copy()
        samp_t = np.zeros(0) if sample_t is None else np.ascontiguousarray(sample_t, float)
        self._samples = K.Samples(samp_t, np.zeros((len(samp_t), 4)))
        self._model = K.Model(self.p, self._breaks, self._coefs)
        self._opt = K.options(rtol=options.rtol, atol=options.atol, max_step=options.max_step,
                              stick_speed=options.stick_speed,
                              max_event_rate=options.max_event_rate, event_tol=options.event_tol,
                              turns=options.record_turns, zero=options.record_zero_passages)
        self._state = K.new_state(self.x0, 1e-3)
        self._work = K.new_work()
        _note_compiling()
        K.init_discrete(self._state, self._model, self._opt)
        self._code = K.DONE
        # The event log: rows [0, _n) of a buffer that grows fourfold; the kernel
        # writes each stretch straight into the free rows (no chunks to merge).
        self._buf = K.new_log(0)
        self._n = 0
        self._events: EventLog | None = None
        self.wall_time = 0.0

    @property
    def t(self) -> float:
        """Time reached, s."""
        return float(self._state.clock[0])

    @property
    def x(self) -> np.ndarray:
        """State reached, ``(phi1, phi2, w1, w2)`` (the kernel's array: do not modify)."""
        return self._state.x

    @property
    def status(self) -> str:
        """``"ok"`` so far, or why the run stopped."""
        return _STATUS[self._code]

    @property
    def events(self) -> EventLog:
        """All events so far.

        Its arrays are views of the run's log: rows already logged never change
        (a longer run writes after them, or into a new, larger buffer).
        """
        if self._events is None:
            self._events = self._rows(0, self._n)
        return self._events

    def _rows(self, i0: int, i1: int) -> EventLog:
        b = self._buf
        return EventLog(b.t[i0:i1], b.kind[i0:i1], b.side[i0:i1], b.xb[i0:i1], b.xa[i0:i1],
                        b.ed[i0:i1])

    def _compact(self) -> None:
        """Copy the log into a buffer of its own size (frees the unused rows)."""
        n = self._n
        if len(self._buf.t) > n:
            self._buf = K.Log(*(a[:n].copy() for a in self._buf))
            self._events = None

    def _room(self, cap: int):
        """The next ``cap`` free rows of the log buffer (grown if needed), as a kernel log."""
        n, b = self._n, self._buf
        m = n + cap
        if m > len(b.t):
            new = K.new_log(max(4 * len(b.t), m))
            for old, a in zip(b, new):
                a[:n] = old[:n]
            self._buf = b = new
        return K.Log(b.t[n:m], b.kind[n:m], b.side[n:m], b.xb[n:m], b.xa[n:m], b.ed[n:m])

    def set_recording(self, *, turns: bool, zero_passages: bool) -> None:
        """Log the turning points / ``phi2 = 0`` passages from now on (or stop logging them).

        Lets a long run record them only where they are analysed (they cost
        time, see :class:`SimulationOptions`). The signs their guards watch
        are re-read from the current state, so no spurious event fires.

        Parameters
        ----------
        turns : bool
            Log the bell's and clapper's turning points.
        zero_passages : bool
            Log the clapper's passages through ``phi2 = 0``.
        """
        self._opt = K.set_recording(self._state, self._opt, turns, zero_passages)

    def set_schedule(self, schedule) -> None:
        """Replace the amplitude schedule from now on (a controller extending its table).

        The run so far is not redone, so ``schedule`` should agree with the old
        one before :attr:`t`. The kernel re-reads the interval of ``t`` and the
        vector field at each :meth:`advance`, so a run stopped at a breakpoint
        and continued here takes the same steps as one given the whole table.

        Parameters
        ----------
        schedule : Schedule or str
            As in :func:`simulate`.
        """
        self.schedule = as_schedule(schedule, bell=self.bell)
        breaks, coefs = self.schedule.pieces(self.torque, self.lr)
        self._breaks = np.ascontiguousarray(breaks, dtype=float)
        self._coefs = np.ascontiguousarray(coefs, dtype=float)
        self._model = K.Model(self.p, self._breaks, self._coefs)

    def fork(self, *, sample_t=None) -> Simulator:
        """An independent copy of the run at its current time (a look-ahead probe).

        The copy shares the event log so far (read-only) and continues on its own.

        Parameters
        ----------
        sample_t : array_like, optional
            New dense sample times for the copy, s, sorted (those before the
            current time are not taken); default: the run's own.
        """
        other = copy.copy(self)
        other.x0 = self.x0.copy()
        # The kernel mutates the state's and the samples' arrays in place: copy them.
        other._state = K.State(*(a.copy() for a in self._state))
        other._samples = K.Samples(self._samples.t, self._samples.x.copy())
        if sample_t is not None:
            st = np.ascontiguousarray(sample_t, dtype=float)
            st = st[st > self.t]  # the kernel writes samples in (t, t_new] from counter 0
            other._samples = K.Samples(st, np.zeros((len(st), 4)))
            other._state.counters[K.C_SAMPLES] = 0
        # The log's rows so far are shared read-only; its free rows must not be.
        other._buf = K.Log(*(a[:self._n].copy() for a in self._buf))
        other._work = K.new_work()  # scratch: separate, so that copies may run side by side
        return other

    def samples(self) -> tuple[np.ndarray, np.ndarray]:
        """Dense samples taken so far: times, s, shape (n,), and states, shape (n, 4)."""
        n = int(self._state.counters[K.C_SAMPLES])
        return self._samples.t[:n], self._samples.x[:n]

    def events_since(self, t0: float) -> EventLog:
        """Events with ``t >= t0``.

        Views of the run's log found by bisection (the log is in time order),
        so looking at a recent window while the run goes on costs no copy.

        Parameters
        ----------
        t0 : float
            Start of the window, s.

        Returns
        -------
        EventLog
        """
        n = self._n
        return self._rows(int(self._buf.t[:n].searchsorted(t0)), n)

    def advance(self, t_end: float) -> str:
        """Integrate on to ``t_end``.

        Parameters
        ----------
        t_end : float
            Model time to reach, s (a time already passed does nothing).

        Returns
        -------
        str
            The status: ``"ok"`` or why the run stopped.
        """
        try:
            t_end = float(t_end)
        except (TypeError, ValueError):
            raise ParameterError(f"t_end must be a number of seconds, got {t_end!r}") from None
        if not (math.isfinite(t_end) and t_end >= 0):
            raise ParameterError(f"t_end must be a non-negative number of seconds, got {t_end!r}")
        if self._code != K.DONE:
            return self.status
        clock = self._state.clock
        # at most ~0.3 s of kernel per call: a signal is handled between calls
        cap = int(min(250_000, 256 + 12 * max(0.0, t_end - float(clock[0]))))
        start = time.perf_counter()
        while clock[0] < t_end:
            code, n_log = K.run(self._state, self._model, self._opt, self._room(cap),
                                self._samples, t_end, self._work)
            if n_log:
                self._n += n_log
                self._events = None
            self._code = code
            if code != K.LOG_FULL:
                break
            self._code = K.DONE
        self.wall_time += time.perf_counter() - start
        return self.status

    def result(self) -> SimulationResult:
        """The run so far as a :class:`SimulationResult`."""
        status = self.status
        message = _MESSAGES[status] + ("" if status == "ok" else f" at t = {self.t:.6g} s")
        n = int(self._state.counters[K.C_SAMPLES])
        samples, counters = self._samples, self._state.counters
        return SimulationResult(
            status=status, message=message, t=float(self.t), x=self.x.copy(), events=self.events,
            sample_t=samples.t[:n].copy(), sample_x=samples.x[:n].copy(), bell=self.bell,
            lr=self.lr, torque=self.torque, schedule=self.schedule, x0=self.x0.copy(),
            options=self.options,
            stats={"n_steps": int(counters[K.C_STEPS]),
                   "n_rejected": int(counters[K.C_REJECTED]),
                   "wall_time": self.wall_time})


def simulate(bell: Bell | None = None, *, lr: float = 0.0, torque: float = REFERENCE_TORQUE,
             t_end: float, launch=None, x0=None, sample_rate: float | None = None,
             sample_from: float = 0.0, options: SimulationOptions | None = None,
             schedule=None) -> SimulationResult:
    """Simulate the bell from ``x0`` (default: at rest) to ``t_end``.

    Parameters
    ----------
    bell : Bell, optional
        Default: the reference bell :func:`~bellopt.params.heart_of_lodz`.
    lr : float
        Yoke offset, m (``< bell.L``).
    torque : float
        Nominal motor torque ``T``, N m (the amplitude after any launch).
    t_end : float
        Model time to reach, s.
    launch : Schedule or str, optional
        The launch, a torque amplitude schedule ``A(t)``: ``"constant"`` (default),
        ``"quadratic"``, a CSV path or a :class:`~bellopt.sim.Schedule`.
    x0 : array_like, shape (4,), optional
        Initial state ``(phi1, phi2, w1, w2)``; default rest, ``x = 0``.
    sample_rate : float, optional
        Dense samples per second (DOP853's 7th-order interpolant, as accurate
        as the steps), at ``sample_from + i / sample_rate``.
    sample_from : float
        Time of the first sample, s (default 0): sample only the end of a long run.
    options : SimulationOptions, optional
    schedule : Schedule or str, optional
        Deprecated name of ``launch``.

    Returns
    -------
    SimulationResult
    """
    launch = renamed_keyword(launch, schedule, where="simulate", name="launch", old="schedule")
    try:
        t_end = float(t_end)
    except (TypeError, ValueError):
        raise ParameterError(f"t_end must be a number of seconds, got {t_end!r}") from None
    samp_t = None
    if sample_rate is not None:
        if not (np.isfinite(sample_rate) and sample_rate > 0):
            raise ParameterError(f"sample_rate must be a positive number, got {sample_rate!r}")
        if not (np.isfinite(sample_from) and 0 <= sample_from):
            raise ParameterError(f"sample_from must be a time >= 0 s, got {sample_from!r}")
        n = int(np.floor((t_end - sample_from) * sample_rate + 1e-9)) + 1
        samp_t = sample_from + np.arange(max(n, 0)) / sample_rate
    sim = Simulator(bell, lr=lr, torque=torque, launch=launch, x0=x0, sample_t=samp_t,
                    options=options)
    sim.advance(t_end)
    sim._compact()  # a result kept for long holds only its rows, not the log's free room
    return sim.result()
