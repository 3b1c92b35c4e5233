"""Checks of continued orbits by forward simulation.

* :func:`check_orbit`: the simulator, started on the orbit, follows it over
  one period (the orbit equations and the simulator agree).
* :func:`check_boundary`: a located stability boundary is real: a run
  started on the orbit (slightly disturbed) just inside stays on it, just
  outside leaves it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..classify import classify
from ..orbit.phases import phases_from_events
from ..sim.simulator import LEAN, simulate
from .orbits import bell_and_design, newton, start_offset, start_state, with_parameter
from .result import STABILITY_KINDS, ContinuationResult, SpecialPoint
from .system import signature

__all__ = ["BoundaryCheck", "OrbitCheck", "check_boundary", "check_orbit", "deviation_history"]


@dataclass(frozen=True)
class OrbitCheck:
    """What :func:`check_orbit` returns: one simulated period against the orbit.

    Attributes
    ----------
    period_error : float
        The simulated return time to the section minus the orbit's period, s.
    state_error : float
        Max-norm of the simulated state at the return minus the orbit's, rad and rad/s.
    same_sequence : bool
        The simulated period's phase events match the orbit's signature.
    """

    period_error: float
    state_error: float
    same_sequence: bool

    @property
    def status(self) -> str:
        """``"ok"`` if the run came back to the section, else ``"no_return"``."""
        return "ok" if math.isfinite(self.period_error) else "no_return"

    @property
    def message(self) -> str:
        """The errors in words."""
        if self.status != "ok":
            return "the run did not come back to the orbit's section"
        return (f"period error {self.period_error:.3g} s, state error {self.state_error:.3g}, "
                f"{'same' if self.same_sequence else 'another'} phase sequence")

    def to_dict(self) -> dict:
        """``period_error``, ``state_error``, ``same_sequence``."""
        return {"period_error": self.period_error, "state_error": self.state_error,
                "same_sequence": self.same_sequence}


@dataclass(frozen=True)
class BoundaryCheck:
    """What :func:`check_boundary` returns: a boundary checked by runs on both sides.

    Attributes
    ----------
    kind : str
        The special point's kind.
    value : float
        Its parameter value.
    offset : float
        Distance of the runs from it, parameter units.
    criterion : str
        What *stays* and *leaves* mean.
    confirmed : bool
        Stays inside and leaves outside.
    message : str
        Why nothing was run (no orbit on the inside), else empty.
    inside, outside : dict or None
        Each run's ``value``, ``initial_deviation``, ``final_deviation`` and
        ``scheme_settled``.
    stays_inside, leaves_outside : bool or None
    """

    kind: str
    value: float
    offset: float
    criterion: str
    confirmed: bool
    message: str = ""
    inside: dict | None = None
    outside: dict | None = None
    stays_inside: bool | None = None
    leaves_outside: bool | None = None

    @property
    def status(self) -> str:
        """``"confirmed"``, ``"not_confirmed"`` or ``"no_orbit"`` (none found inside)."""
        if self.inside is None:
            return "no_orbit"
        return "confirmed" if self.confirmed else "not_confirmed"

    def to_dict(self) -> dict:
        """JSON-ready dict (the ``simulation_check`` of ``points.json``)."""
        out = {"kind": self.kind, "value": self.value, "offset": self.offset,
               "criterion": self.criterion}
        if self.inside is None:
            out.update(confirmed=self.confirmed, message=self.message)
            return out
        out.update(inside=self.inside, outside=self.outside, stays_inside=self.stays_inside,
                   leaves_outside=self.leaves_outside, confirmed=self.confirmed)
        return out


def _q(result: ContinuationResult, value: float) -> np.ndarray:
    return with_parameter(result.base["bell"], result.base["q0"], result.param, value)


def check_orbit(result: ContinuationResult, index: int) -> OrbitCheck:
    """Simulate one period from branch point ``index`` and compare with the orbit.

    Parameters
    ----------
    result : ContinuationResult
    index : int
        Branch point.

    Returns
    -------
    OrbitCheck
    """
    p = result.points[index]
    sys = result.systems[p.segment]
    q = _q(result, p.value)
    bell, lr, torque = bell_and_design(result.base["bell"], q)
    x0 = start_state(sys, p.z, q)
    t0 = start_offset(sys, p.z)
    run = simulate(bell, lr=lr, torque=torque, t_end=p.period * 1.2, x0=x0,
                   options=LEAN)
    Y, _ = sys.unpack(p.z)
    side = sys.phases[-1].end_side
    ex = run.events.select("zone_exit")
    ex = ex.window(p.period - t0 - 0.3 * p.period, p.period - t0 + 0.3 * p.period)
    keep = ex.side == side
    if not keep.any():
        return OrbitCheck(period_error=math.inf, state_error=math.inf, same_sequence=False)
    j = int(np.flatnonzero(keep)[np.argmin(np.abs(ex.t[keep] - (p.period - t0)))])

    phases = phases_from_events(run.events, t_from=0.0, x_from=x0, t_until=float(ex.t[j]) + 1e-9,
                                state={"mode": "free", "sigma": 0, "zone": 0, "sign": 0})
    # started inside phase 0, the run's phases up to that exit end at the orbit's events
    return OrbitCheck(period_error=float(ex.t[j] + t0 - p.period),
                      state_error=float(np.max(np.abs(ex.x_after[j] - Y[0]))),
                      same_sequence=signature(phases) == sys.signature)


def deviation_history(bell, lr, torque, x0, y_section, side, t_end, schedule=None):
    """Distance of the simulated state at each zone exit on edge ``side`` to ``y_section``.

    Parameters
    ----------
    bell : Bell
    lr, torque : float
        m, N m.
    x0 : array_like, shape (4,)
        Start state.
    y_section : ndarray, shape (4,)
        The orbit's state just after the zone exit.
    side : int
        Zone edge, +1 or -1.
    t_end : float
        s.
    schedule : Schedule, optional

    Returns
    -------
    t : ndarray
        Times of the exits, s.
    d : ndarray
        Max-norm distances, rad and rad/s.
    run : SimulationResult
    """
    run = simulate(bell, lr=lr, torque=torque, t_end=t_end, x0=x0, launch=schedule)
    ex = run.events.select("zone_exit")
    keep = ex.side == side
    return ex.t[keep], np.max(np.abs(ex.x_after[keep] - y_section), axis=1), run


def _run_check(result, sys, z, value, x_from, duration, perturbation):
    q = _q(result, value)
    bell, lr, torque = bell_and_design(result.base["bell"], q)
    x0 = x_from.copy()
    x0[2] += perturbation
    Y, _ = sys.unpack(z)
    _, d, run = deviation_history(bell, lr, torque, x0, Y[0], sys.phases[-1].end_side, duration)
    if len(d) < 4:
        return {"value": value, "final_deviation": math.inf, "initial_deviation": math.nan,
                "scheme_settled": classify(run).scheme}
    n = max(1, len(d) // 10)
    return {"value": float(value), "initial_deviation": float(d[0]),
            "final_deviation": float(np.max(d[-n:])), "scheme_settled": classify(run).scheme}


def _nearest(result, segment, value, stable):
    """Solution vector of the branch point of ``segment`` with the given stability whose
    parameter is nearest ``value`` (a Newton start that avoids the singular fold point)."""
    pts = [p for p in result.points if p.segment == segment and p.stable == stable]
    pts = pts or [p for p in result.points if p.segment == segment]
    return min(pts, key=lambda p: abs(p.value - value)).z


def check_boundary(result: ContinuationResult, point: SpecialPoint, *, offset: float,
                   duration: float = 3600.0, perturbation: float = 1e-4) -> BoundaryCheck:
    """Check a located boundary by simulation on both sides.

    Inside (on the stable side, ``offset`` from it in the parameter) the orbit
    is solved and a run is started on it with ``w1`` disturbed by
    ``perturbation`` rad/s; *stays* means the distance to the orbit at its
    section over the last tenth of the run is at most the distance at the
    first return. Outside the same is done from the orbit beyond the point
    (or, past a fold or a grazing not followed, from the orbit at the point);
    *leaves* means that distance grew a hundredfold or the settled scheme
    is another one.

    Parameters
    ----------
    result : ContinuationResult
    point : SpecialPoint
        A stability boundary or a grazing/sequence change not followed.
    offset : float
        Distance from the point on each side, parameter units.
    duration : float
        Length of each run, s.
    perturbation : float
        Disturbance of the bell's velocity at the start, rad/s.

    Returns
    -------
    BoundaryCheck
    """
    p = result.points[point.index]
    sys = result.systems[p.segment]
    travel = 1.0 if result.target >= result.start else -1.0
    if point.kind in STABILITY_KINDS:
        stable_before = point.detail.get("stable_before", True)
    else:
        stable_before = True
    inside_dir = -travel if stable_before else travel
    if point.kind == "fold":  # the orbit exists on one side only: the side it came from
        inside_dir = -travel
    v_in, v_out = point.value + inside_dir * offset, point.value - inside_dir * offset
    z_in, _ = newton(sys, _nearest(result, p.segment, v_in, True), _q(result, v_in))
    head = {"kind": point.kind, "value": point.value, "offset": offset,
            "criterion": "stays: final distance to the orbit at the section <= the first one; "
                         "leaves: grown x100 or another settled scheme"}
    if z_in is None:
        return BoundaryCheck(**head, confirmed=False, message="no orbit found on the inside")
    inside = _run_check(result, sys, z_in, v_in, start_state(sys, z_in, _q(result, v_in)),
                               duration, perturbation)
    z_out = None
    if point.kind in ("branch_point", "period_doubling", "torus"):
        z_out, _ = newton(sys, _nearest(result, p.segment, v_out, False), _q(result, v_out))
    z_ref = z_out if z_out is not None else p.z
    x_from = start_state(sys, z_ref, _q(result, v_out if z_out is not None else point.value))
    outside = _run_check(result, sys, z_ref, v_out, x_from, duration, perturbation)
    stays = bool(inside["final_deviation"] <= inside["initial_deviation"])
    leaves = bool(outside["final_deviation"] >= 100 * max(outside["initial_deviation"], 1e-12)
                  or outside["scheme_settled"] != p.scheme)
    return BoundaryCheck(**head, confirmed=stays and leaves, inside=inside, outside=outside,
                         stays_inside=stays, leaves_outside=leaves)
