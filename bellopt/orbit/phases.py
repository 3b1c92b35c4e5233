"""Phase sequences of the hybrid model, read from a forward simulation.

A *phase* is a smooth segment of the motion: free flight or clapper stuck to
the bell, motor zone in or out, motor direction fixed. It ends at one event
(an impact, a stick, a release, a zone entry or exit, a motor reversal);
the event's guard is zero there and its reset links it to the next phase.
Inside a phase the motor's direction ``s`` is constant, so neither ``sgn``
nor the zone test appears in any equation: the optimiser and the periodic
orbit solver build their equations from these phases and the CasADi model.

A *push* is a maximal run of phases inside the motor zone with one motor
direction; each push has one torque amplitude (the optimiser's control).
A *pass* ends at a zone exit.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from ..classify import scheme_of_pattern
from ..params import ZONE_INDEX
from ..sim.events import CONTACT_KINDS, EVENT_CODE
from ..sim.model import build_model

__all__ = ["Phase", "phases_from_events", "phase_rhs", "phase_guard", "phase_reset",
           "PHASE_EVENTS", "count_passes", "renumber", "append_orbit", "orbit_scheme"]

#: Event kinds that end a phase (the others are recorded only).
PHASE_EVENTS = CONTACT_KINDS + ("release", "zone_enter", "zone_exit", "motor_reverse")
_CODES = {EVENT_CODE[k]: k for k in PHASE_EVENTS}
#: A bounce sequence ending in a stick is collapsed into one plastic impact
#: when its free flights are all shorter than this, s.
CHATTER_GAP = 1e-2


@dataclass(frozen=True)
class Phase:
    """One smooth phase of the hybrid motion.

    Attributes
    ----------
    mode : str
        ``"free"`` or ``"stuck"``.
    sigma : int
        Contact side while stuck (+1: ``phi2 - phi1 = +alpha``); 0 in free flight.
    zone : int
        1 inside the motor zone ``|phi1| <= pi/15``, 0 outside.
    sign : int
        Motor direction ``s`` (+1/-1) inside the zone; 0 outside.
    push : int
        Index of the push (control) driving the phase; -1 outside the zone.
    bell_side : int
        Outside the zone: the side of ``phi1`` (+1/-1); 0 inside.
    end : str
        Kind of the event that ends the phase (one of :data:`PHASE_EVENTS`).
    end_side : int
        Contact side (impacts, sticks, releases) or zone-edge side (zone events)
        of the ending event; 0 for motor reversals.
    t0 : float
        Start time in the source simulation, s.
    duration : float
        Duration in the source simulation, s.
    x0, x1 : tuple of float
        State at the start (after the previous reset) and at the end (before
        the ending event's reset) in the source simulation.
    """

    mode: str
    sigma: int
    zone: int
    sign: int
    push: int
    bell_side: int
    end: str
    end_side: int
    t0: float
    duration: float
    x0: tuple
    x1: tuple


def _sgn(v: float) -> int:
    return 1 if v >= 0 else -1


def phases_from_events(events, *, t_from: float = 0.0, x_from=None, n_passes: int | None = None,
                       t_until: float = math.inf, state=None):
    """Split a simulated motion into phases.

    Parameters
    ----------
    events : EventLog
        The run's events (any kinds; recorded-only kinds are skipped).
    t_from : float
        Start time, s: the first phase starts here (an event time or 0).
    x_from : array_like, shape (4,), optional
        State at ``t_from``; default rest (``t_from`` must then be 0).
    n_passes : int, optional
        Stop at the end of the ``n_passes``-th zone exit after ``t_from``.
    t_until : float
        Otherwise stop at the last phase event at or before this time, s.
    state : dict, optional
        Discrete state at ``t_from``: ``mode, sigma, zone, sign`` (default: at
        rest in the zone, free, ``s = +1``).

    Returns
    -------
    list of Phase
        In time order; pushes numbered from 0.
    """
    st = dict(mode="free", sigma=0, zone=1, sign=1) if state is None else dict(state)
    x = np.zeros(4) if x_from is None else np.asarray(x_from, float)
    bell_side = 0 if st["zone"] else _sgn(x[0])
    push = 0 if st["zone"] else -1
    n_push = push + 1
    t, phases, passes = t_from, [], 0
    mask = (events.t > t_from + 1e-12) & (events.t <= t_until) & np.isin(events.kind, list(_CODES))
    idx = np.flatnonzero(mask)
    i = 0
    while i < len(idx):
        j = idx[i]
        kind, side = _CODES[int(events.kind[j])], int(events.side[j])
        xb, xa, te = events.x_before[j], events.x_after[j], float(events.t[j])
        if kind == "impact":
            # A Zeno bounce sequence that ends in a stick is one plastic impact.
            k = i
            while (k + 1 < len(idx) and events.t[idx[k + 1]] - events.t[idx[k]] < CHATTER_GAP
                   and _CODES[int(events.kind[idx[k + 1]])] in CONTACT_KINDS
                   and int(events.side[idx[k + 1]]) == side):
                k += 1
                if _CODES[int(events.kind[idx[k]])] == "stick":
                    break
            if k > i and _CODES[int(events.kind[idx[k]])] == "stick":
                kind, xa = "stick", events.x_after[idx[k]]
                i = k
        phases.append(Phase(mode=st["mode"], sigma=st["sigma"] if st["mode"] == "stuck" else 0,
                            zone=st["zone"], sign=st["sign"] if st["zone"] else 0,
                            push=push if st["zone"] else -1,
                            bell_side=0 if st["zone"] else bell_side, end=kind,
                            end_side=0 if kind == "motor_reverse" else side, t0=t,
                            duration=te - t, x0=tuple(map(float, x)), x1=tuple(map(float, xb))))
        t, x = te, np.asarray(xa, float)
        new_push = False
        if kind in CONTACT_KINDS:
            if kind == "stick":
                st["mode"], st["sigma"] = "stuck", side
            if st["zone"] and x[2] != 0 and _sgn(x[2]) != st["sign"]:
                st["sign"], new_push = _sgn(x[2]), True
        elif kind == "release":
            st["mode"], st["sigma"] = "free", 0
        elif kind == "zone_enter":
            st["zone"], st["sign"], new_push = 1, _sgn(xb[2]), True
        elif kind == "zone_exit":
            st["zone"], bell_side = 0, side
            passes += 1
        elif kind == "motor_reverse":
            st["sign"], new_push = -st["sign"], True
        if new_push:
            push, n_push = n_push, n_push + 1
        i += 1
        if n_passes is not None and passes >= n_passes:
            break
    return phases


def count_passes(phases) -> int:
    """Number of zone exits in a phase list."""
    return sum(ph.end == "zone_exit" for ph in phases)


def renumber(phases, first: int = 0):
    """Phases with pushes renumbered consecutively from ``first``."""
    out, mapping = [], {}
    for ph in phases:
        if ph.push >= 0 and ph.push not in mapping:
            mapping[ph.push] = first + len(mapping)
        out.append(replace(ph, push=mapping.get(ph.push, -1)))
    return out


def append_orbit(head, orbit_phases, periods: int = 1):
    """``head`` followed by ``periods`` periods of the orbit's phases (a launch guess
    whose last passes already have the target's event pattern).

    ``head`` must end at a zone exit; the orbit's phases are rotated to start
    just after its zone exit on the same edge. Pushes are renumbered, start
    times shifted; the orbit's states are the guess there.
    """
    e = head[-1].end_side
    k = next(i for i, ph in enumerate(orbit_phases) if ph.end == "zone_exit" and ph.end_side == e)
    period = list(orbit_phases[k + 1:]) + list(orbit_phases[:k + 1])
    out = list(head)
    first = max((ph.push for ph in head), default=-1) + 1
    for _ in range(periods):
        t = out[-1].t0 + out[-1].duration
        tail = []
        for ph in period:
            tail.append(replace(ph, t0=t))
            t += ph.duration
        out += renumber(tail, first)
        first = max(ph.push for ph in out) + 1
    return out


# -- equations of a phase (all from the CasADi model) ---------------------------------
def phase_rhs(ph: Phase, x, p, amp):
    """``xdot`` of phase ``ph`` (CasADi expression); ``amp`` is the push's amplitude, N m."""
    m = build_model()
    u = amp * ph.sign * ph.zone
    if ph.mode == "free":
        return m.free_rhs(x, p, u)
    return m.stuck_rhs(x, p, u, ph.sigma)[0]


def phase_guard(ph: Phase, x, p, amp):
    """Guard of the event ending ``ph``: zero at the event (CasADi expression)."""
    m = build_model()
    if ph.end in CONTACT_KINDS:
        g = m.guards(x, p)
        return g[0] if ph.end_side > 0 else g[1]
    if ph.end == "release":
        return m.stuck_rhs(x, p, amp * ph.sign * ph.zone, ph.sigma)[1]
    if ph.end in ("zone_enter", "zone_exit"):
        return x[0] - ph.end_side * p[ZONE_INDEX]
    if ph.end == "motor_reverse":
        return x[2]
    raise ValueError(f"unknown phase end {ph.end!r}")


def phase_reset(ph: Phase, x, p):
    """State after the event ending ``ph`` (CasADi expression)."""
    m = build_model()
    if ph.end == "impact":
        return m.impact(x, p)[0]
    if ph.end == "stick":
        xp = m.plastic(x, p)[0]
        return ca.vertcat(xp[0], xp[0] + ph.end_side * p[7], xp[2], xp[3])
    return x


def orbit_scheme(phases, p) -> str:
    """Ringing scheme of one period of phases (as the classifier names it).

    Parameters
    ----------
    phases : list of Phase
        One period, with end states ``x1`` of this orbit.
    p : ndarray, shape (15,)
        Model parameters (for the impact map: falling means ``w2`` changes sign at the impact).
    """
    if any(ph.end == "stick" or ph.mode == "stuck" for ph in phases):
        return "sticking"
    impacts = [ph for ph in phases if ph.end == "impact"]
    if not impacts:
        return "no_impact"
    m = build_model()
    falling = tuple(bool(ph.x1[3] * np.asarray(m.impact(np.asarray(ph.x1), p)[0]).ravel()[3] < 0)
                    for ph in impacts)
    return scheme_of_pattern(len(impacts), tuple(ph.end_side for ph in impacts), falling)[0]
