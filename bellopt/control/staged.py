"""Push-by-push runs: the amplitude of each push is decided when the push starts.

A *push* is a stretch inside the motor zone with one motor direction: it
starts at a zone entry or at a motor reversal (the bell turning inside the
zone; the first push starts at rest at ``t = 0``). The decision for a push
is made at its start, from what happened up to then. Its table row runs from
the middle of the motor-off stretch before the zone entry (or from the
reversal) to the same point before the next push: outside the zone the motor
is off, so the amplitude there changes nothing, and the plant can be stopped
at the row boundary while a forked probe looks ahead to the push start.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..sim.events import CONTACT_KINDS, EVENT_CODE, EventLog
from ..sim.schedules import PiecewiseConstant

__all__ = ["ENCODER_KINDS", "PUSH_STARTS", "Measurements", "StagedRun", "audible", "nudge_into_zone",
           "run_staged", "table"]

#: Events that start a push.
PUSH_STARTS = ("zone_enter", "motor_reverse")
#: Events an angle encoder sees (bell angle thresholds and the bell's turning points).
ENCODER_KINDS = ("zone_enter", "zone_exit", "motor_reverse", "bell_turn")
_EPS = 1e-9          # s: an event this close to a decision time is that decision's event
_CHUNK = 1.0         # s of model time per look-ahead step


def table(rows, gain: float = 1.0) -> PiecewiseConstant:
    """A time table with every amplitude times ``gain``.

    Parameters
    ----------
    rows : sequence of (float, float, float)
        ``(t_start, t_end, A)``, s, s, N m.
    gain : float
    """
    return PiecewiseConstant(tuple((a, b, gain * amp) for a, b, amp in rows))


def nudge_into_zone(x, zone: float) -> np.ndarray:
    """A zone-entry state moved 1e-12 rad inside the zone.

    A run started there then begins with the motor on instead of firing the entry again.

    Parameters
    ----------
    x : array_like, shape (4,)
        ``(phi1, phi2, w1, w2)``.
    zone : float
        Half-width of the motor zone, rad (``Bell.motor_zone``).
    """
    x = np.array(x, dtype=float)
    if abs(x[0]) >= zone - 1e-12:
        x[0] = np.sign(x[0]) * (zone - 1e-12)
    return x


@dataclass(frozen=True)
class Measurements:
    """What the encoder has seen when push ``k`` starts.

    Attributes
    ----------
    t : float
        Time of the push start, s.
    phi1, w1 : float
        Bell angle (rad) and angular velocity (rad/s) then.
    events : EventLog
        Encoder events so far (zone entries and exits, the bell's turning points).
    sample_t : ndarray, shape (n,)
        Encoder sample times up to ``t``, s.
    sample_phi1, sample_w1 : ndarray, shape (n,)
        Bell angle (rad) and angular velocity (rad/s) at ``sample_t``.
    impact_t : ndarray, shape (m,)
        Times of the impacts heard so far (closing speed at least the
        ``audible_speed`` given to :func:`run_staged`), s: what a microphone
        gives. Empty when ``audible_speed`` is None.
    """

    t: float
    phi1: float
    w1: float
    events: EventLog
    sample_t: np.ndarray
    sample_phi1: np.ndarray
    sample_w1: np.ndarray
    impact_t: np.ndarray = field(default_factory=lambda: np.zeros(0))


def audible(impacts: EventLog, v_min: float) -> np.ndarray:
    """Times of the impacts a microphone hears: closing speed at least ``v_min``.

    Parameters
    ----------
    impacts : EventLog
        Impacts and sticks.
    v_min : float
        Smallest relative angular velocity ``|w2 - w1|`` heard, rad/s.

    Returns
    -------
    ndarray, shape (n,)
        s.
    """
    xb = impacts.x_before
    return impacts.t[np.abs(xb[:, 3] - xb[:, 2]) >= v_min] if len(impacts) else np.zeros(0)


def _measure(t_dec, seen, probe, x_start, heard) -> Measurements:
    st, sx = probe.samples()
    n = int(np.searchsorted(st, t_dec + _EPS, side="right"))
    return Measurements(t=float(t_dec), phi1=float(x_start[0]), w1=float(x_start[2]), events=seen,
                        sample_t=st[:n], sample_phi1=sx[:n, 0], sample_w1=sx[:n, 2],
                        impact_t=np.asarray(heard, float))


@dataclass
class StagedRun:
    """Outcome of :func:`run_staged`.

    Attributes
    ----------
    rows : list of (float, float, float)
        ``(t_start, t_end, A)`` per decided push, commanded amplitude, s and N m.
    decisions : list of float
        Push start times, s (one more than ``rows`` if the last call said "done").
    events : EventLog
        Encoder events seen up to the last decision.
    status : str
        ``"ok"``, ``"max_pushes"``, or ``"no_next_push"`` (the bell did not come
        back into the zone within ``max_wait``), or the simulator's status.
    """

    rows: list
    decisions: list
    events: EventLog
    status: str


def _next_start(sim, t_dec: float, max_wait: float):
    """Fork ``sim`` and run the fork on to the next push start after ``t_dec``.

    Returns ``(t_boundary, t_start, probe)`` or ``None``.
    """
    probe = sim.fork()
    t_stop = t_dec + max_wait
    t = max(sim.t, t_dec)
    while t < t_stop:
        t = min(t + _CHUNK, t_stop)
        if probe.advance(t) != "ok":
            return None
        ev = probe.events_since(t_dec + _EPS)
        starts = ev.select(*PUSH_STARTS)
        if not len(starts):
            continue
        t_s = float(starts.t[0])
        if starts.kind[0] == EVENT_CODE["motor_reverse"]:
            return t_s, t_s, probe
        ex = ev.select("zone_exit").window(-np.inf, t_s)
        t_x = float(ex.t[-1]) if len(ex) else t_dec
        return 0.5 * (t_x + t_s), t_s, probe
    return None


def run_staged(sim, decide, *, gain: float = 1.0, max_pushes: int = 200,
               max_wait: float = 20.0, audible_speed: float | None = None) -> StagedRun:
    """Run ``sim`` push by push, asking ``decide`` for each push's amplitude.

    Parameters
    ----------
    sim : Simulator
        At ``t = 0``; its schedule is replaced as the table grows.
    decide : callable
        ``decide(k, measurements, rows) -> float or None``: the commanded
        amplitude of push ``k``, given the :class:`Measurements` at its start
        and the rows decided so far; None ends
        the launch (the motor runs at the simulator's torque from the row boundary on).
    gain : float
        The plant receives ``gain`` times each commanded amplitude.
    max_pushes : int
    max_wait : float
        Longest wait for the next push start, s.
    audible_speed : float, optional
        Give the decisions the times of the impacts with at least this closing
        speed, rad/s (a microphone); None: the encoder only.

    Returns
    -------
    StagedRun
    """
    rows, decisions, parts = [], [0.0], []
    t_b = t_dec = 0.0
    status = "max_pushes"
    seen = EventLog.concatenate([])
    heard = []
    meas = _measure(0.0, seen, sim, sim.x, heard)
    for k in range(max_pushes):
        amp = decide(k, meas, rows)
        if amp is None:
            status = "ok"
            break
        rows.append((t_b, t_b + max_wait, float(amp)))
        sim.set_schedule(table(rows, gain))
        nxt = _next_start(sim, t_dec, max_wait)
        if nxt is None:
            status = "no_next_push" if sim.status == "ok" else sim.status
            sim.advance(t_b + max_wait)
            break
        t_b2, t_dec2, probe = nxt
        rows[-1] = (t_b, t_b2, float(amp))
        sim.set_schedule(table(rows, gain))
        new = probe.events_since(t_dec + _EPS).window(-np.inf, t_dec2 + _EPS)
        parts.append(new.select(*ENCODER_KINDS))
        if audible_speed is not None:
            heard.extend(audible(new.select(*CONTACT_KINDS), audible_speed))
        seen = EventLog.concatenate(parts)
        parts = [seen]
        start = seen.select(*PUSH_STARTS)
        meas = _measure(t_dec2, seen, probe, start.x_before[-1], heard)
        sim.advance(t_b2)
        t_b, t_dec = t_b2, t_dec2
        decisions.append(t_dec)
    return StagedRun(rows=rows, decisions=decisions, events=seen, status=status)
