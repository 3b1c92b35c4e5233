"""Loads of one run at its samples and events: :func:`loads` and :class:`Loads`.

The bearing force comes from the model's ``loads_free`` / ``loads_stuck``
(docs/model.rst, 'Loads on the bearings'), compiled through the generated
module; this module only works out, for every sample and event, which phase
the hybrid system was in and what the motor's input was.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..params import ParameterError
from ..sim.events import EVENT_KINDS
from ..sim.model import build_model
from . import _eval

__all__ = ["Loads", "loads", "window_peaks"]

_STICK, _RELEASE = EVENT_KINDS.index("stick"), EVENT_KINDS.index("release")
_IMPACT = EVENT_KINDS.index("impact")
_ZONE_ENTER, _ZONE_EXIT = EVENT_KINDS.index("zone_enter"), EVENT_KINDS.index("zone_exit")
_REVERSE = EVENT_KINDS.index("motor_reverse")


@dataclass(frozen=True)
class Loads:
    """The bearing loads of a run at its dense samples and at its events.

    Sign conventions (docs/model.rst, 'Loads on the bearings'): the force the
    bearings put on the tower at the axis ``o1`` (after the ``l_r`` shift);
    ``horizontal`` positive towards the side of positive ``phi1``, ``vertical``
    positive downwards (``(M + m) g`` at rest).

    Attributes
    ----------
    status, message : str
        Those of the run.
    weight : float
        ``(M + m) g``, N.
    lr, torque : float
        Yoke offset (m) and nominal motor torque (N m) of the run.
    t : ndarray, shape (n,)
        Sample times, s.
    horizontal, vertical : ndarray, shape (n,)
        ``H`` and ``V`` at the samples, N.
    motor_torque : ndarray, shape (n,)
        Motor torque on the bell, N m; its reaction on the frame is minus this.
    power : ndarray, shape (n,)
        Mechanical power of the motor, ``M_t w1``, W.
    event_t : ndarray, shape (e,)
        Times of all logged events, s.
    event_kind : ndarray of int, shape (e,)
        Index into :data:`bellopt.sim.EVENT_KINDS`.
    horizontal_before, horizontal_after, vertical_before, vertical_after : ndarray, shape (e,)
        ``H`` and ``V`` just before and just after each event, N (they differ where
        the accelerations jump: impacts, sticks, releases, the motor switching).
    impulse_t : ndarray, shape (i,)
        Times of the impacts (sticks included), s.
    impulse_horizontal, impulse_vertical : ndarray, shape (i,)
        Bearing impulse on the tower at each impact, N s (same signs as the forces):
        the jump of the total linear momentum.
    """

    status: str
    message: str
    weight: float
    lr: float
    torque: float
    t: np.ndarray
    horizontal: np.ndarray
    vertical: np.ndarray
    motor_torque: np.ndarray
    power: np.ndarray
    event_t: np.ndarray
    event_kind: np.ndarray
    horizontal_before: np.ndarray
    horizontal_after: np.ndarray
    vertical_before: np.ndarray
    vertical_after: np.ndarray
    impulse_t: np.ndarray
    impulse_horizontal: np.ndarray
    impulse_vertical: np.ndarray

    @property
    def motor_reaction(self) -> np.ndarray:
        """Torque of the motor on the frame at the samples, N m, shape (n,)."""
        return -self.motor_torque

    def peaks(self, t0: float = -math.inf, t1: float = math.inf) -> dict:
        """Peak ``|H|``, peak and lowest ``V`` over ``[t0, t1]`` (samples and events).

        Parameters
        ----------
        t0, t1 : float
            Window, s.

        Returns
        -------
        dict
            ``peak_horizontal``, ``peak_vertical``, ``min_vertical`` (N; NaN if
            the window holds no sample and no event).
        """
        return window_peaks(self, t0, t1)

    def to_dict(self) -> dict:
        """JSON-ready summary: status, weight, counts, peaks over the whole run, impulses."""
        pk = self.peaks()
        return {"status": self.status, "message": self.message, "weight": self.weight,
                "lr": self.lr, "torque": self.torque, "n_samples": int(len(self.t)),
                **{k: (float(v) if math.isfinite(v) else None) for k, v in pk.items()},
                "impulses": [{"t": float(a), "horizontal": float(b), "vertical": float(c)}
                             for a, b, c in zip(self.impulse_t, self.impulse_horizontal,
                                                self.impulse_vertical)]}

    def to_pandas(self):
        """Samples as a DataFrame: ``t, horizontal, vertical, motor_torque, power``."""
        import pandas as pd

        return pd.DataFrame({"t": self.t, "horizontal": self.horizontal,
                             "vertical": self.vertical, "motor_torque": self.motor_torque,
                             "power": self.power})

    def impulses_to_pandas(self):
        """Impacts as a DataFrame: ``t, horizontal, vertical`` (N s)."""
        import pandas as pd

        return pd.DataFrame({"t": self.impulse_t, "horizontal": self.impulse_horizontal,
                             "vertical": self.impulse_vertical})


def window_peaks(ld: Loads, t0: float, t1: float) -> dict:
    """Peak ``|H|``, peak and lowest ``V`` of ``ld`` over ``[t0, t1]`` (samples and events).

    Parameters
    ----------
    ld : Loads
    t0, t1 : float
        Window, s.

    Returns
    -------
    dict
        ``peak_horizontal``, ``peak_vertical``, ``min_vertical``, N.
    """
    i0, i1 = np.searchsorted(ld.t, t0, "left"), np.searchsorted(ld.t, t1, "right")
    j0, j1 = np.searchsorted(ld.event_t, t0, "left"), np.searchsorted(ld.event_t, t1, "right")
    h = np.concatenate([ld.horizontal[i0:i1], ld.horizontal_before[j0:j1],
                        ld.horizontal_after[j0:j1]])
    v = np.concatenate([ld.vertical[i0:i1], ld.vertical_before[j0:j1], ld.vertical_after[j0:j1]])
    if not len(h):
        return {"peak_horizontal": math.nan, "peak_vertical": math.nan, "min_vertical": math.nan}
    return {"peak_horizontal": float(np.abs(h).max()), "peak_vertical": float(v.max()),
            "min_vertical": float(v.min())}


def loads(result, *, events_from: float = -math.inf) -> Loads:
    """Bearing loads of a run at every dense sample and every logged event.

    Parameters
    ----------
    result : SimulationResult
        A run of :func:`bellopt.simulate` (its samples, if any, and its event log).
    events_from : float, optional
        Evaluate the loads at the events from this time on only, s (earlier events get
        NaN and no impulse; they still give the phase and motor state at later samples).
        A window of a long run needs only its own events.

    Returns
    -------
    Loads

    Notes
    -----
    The phase (free flight or stuck on a side), the motor zone and the motor's
    direction at a sample are those after the last event before it, as the
    simulator's discrete state; the motor amplitude is the run's schedule
    ``A(t)``. At ``w1 = 0`` inside the zone the motor's sign is that of the
    kernel's rule (``motor_reverse`` events: the new sign after, the old one
    before; at the start from rest: the sign of the bell's acceleration).
    """
    if not hasattr(result, "events") or not hasattr(result, "sample_x"):
        raise ParameterError(f"loads needs a SimulationResult, got {type(result).__name__}")
    bell, ev = result.bell, result.events
    p = bell.vector(result.lr)
    weight = (bell.M + bell.m) * bell.g
    x0 = np.asarray(result.x0, float)
    zone0 = int(abs(x0[0]) <= bell.motor_zone)
    breaks, coefs = result.schedule.pieces(result.torque, result.lr)
    breaks = np.ascontiguousarray(breaks, dtype=float)
    coefs = np.ascontiguousarray(coefs, dtype=float)
    # Motor sign at the start, as the kernel's init_discrete sets it.
    if x0[2] != 0.0:
        s0 = 1.0 if x0[2] >= 0 else -1.0
    else:
        a1 = float(build_model().free_rhs(x0, p, float(coefs[0, 0]) * zone0)[2])
        s0 = 1.0 if a1 >= 0 else -1.0
    t = np.ascontiguousarray(result.sample_t, dtype=float)
    x = np.ascontiguousarray(result.sample_x, dtype=float).reshape(-1, 4)
    out_s = np.empty((len(t), 3))
    out_e = np.empty((len(ev.t), 4))
    _eval.run_loads(t, x, np.ascontiguousarray(ev.t, dtype=float),
                    np.ascontiguousarray(ev.kind, dtype=np.int64),
                    np.ascontiguousarray(ev.side, dtype=np.int64),
                    np.ascontiguousarray(ev.x_before, dtype=float),
                    np.ascontiguousarray(ev.x_after, dtype=float), p, breaks, coefs, zone0, s0,
                    out_s, out_e, float(events_from))
    hv = out_s
    mt = out_s[:, 2]
    hb, ha = out_e[:, 0:2], out_e[:, 2:4]
    contact = ((ev.kind == _IMPACT) | (ev.kind == _STICK)) & (ev.t >= events_from)
    J = _eval.impulses(ev.x_before[contact], ev.x_after[contact], p)
    return Loads(status=result.status, message=result.message, weight=float(weight),
                 lr=float(result.lr), torque=float(result.torque), t=np.asarray(t, float),
                 horizontal=hv[:, 0], vertical=hv[:, 1], motor_torque=mt, power=mt * x[:, 2],
                 event_t=np.asarray(ev.t, float), event_kind=np.asarray(ev.kind),
                 horizontal_before=hb[:, 0], horizontal_after=ha[:, 0],
                 vertical_before=hb[:, 1], vertical_after=ha[:, 1],
                 impulse_t=np.asarray(ev.t[contact], float), impulse_horizontal=J[:, 0],
                 impulse_vertical=J[:, 1])
