"""Entry points: the starting orbit of a scheme, :func:`continue_orbit`, and
:func:`find_orbit` (the target orbit: from rest, else by continuation)."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..classify import DEFAULT_AT, classify
from ..orbit.periodic import OrbitNotFound, PeriodicOrbit, orbit_from_run, period_phases
from ..orbit.phases import orbit_scheme
from ..params import Bell, ParameterError, heart_of_lodz
from ..sim.simulator import NO_PASSAGES, simulate
from .branch import run_branch
from .orbits import (
    newton,
    parameter_vector,
    system_from_phases,
    to_periodic_orbit,
    update_phases,
    with_parameter,
)
from .result import ContinuationOptions, ContinuationResult
from .system import PARAM_INDEX, PhaseSystem

__all__ = [
    "PARAMETERS",
    "find_orbit",
    "StartOrbit",
    "continue_orbit",
    "orbit_at",
    "start_orbit",
]

#: Names accepted as the continuation parameter.
PARAMETERS = tuple(PARAM_INDEX)


@dataclass(frozen=True)
class StartOrbit:
    """A converged orbit to start a continuation from.

    Attributes
    ----------
    system : PhaseSystem
    z : ndarray
        Solution vector of ``system``.
    q : ndarray, shape (16,)
        Parameters ``(p, T)``.
    scheme : str
    info : str
        How it was found.
    """

    system: PhaseSystem
    z: np.ndarray
    q: np.ndarray
    scheme: str
    info: str

    def periodic_orbit(self) -> PeriodicOrbit:
        """As the launch optimiser's :class:`~bellopt.orbit.periodic.PeriodicOrbit`."""
        return to_periodic_orbit(self.system, self.z, self.q, scheme=self.scheme)


def _from_rest(bell, lr, torque, t_settle):
    """``[(launch, scheme, run)]`` of the constant and quadratic launches from rest."""
    out = []
    for sched in ("constant", "quadratic"):
        # turning points recorded: the classifier needs them to tell no_impact motion
        run = simulate(bell, lr=lr, torque=torque, t_end=t_settle, launch=sched,
                       options=NO_PASSAGES)
        out.append((sched, classify(run).scheme if run.status == "ok" else f"({run.status})", run))
    return out


def _orbit_of_run(run, q):
    c = classify(run)
    phases = period_phases(run.events, c.period)
    if any(ph.mode == "stuck" or ph.end == "stick" for ph in phases):
        raise OrbitNotFound("sticking orbits are not supported (the clapper rests on the bell)")
    system, z0 = system_from_phases(phases)
    z, err = newton(system, z0, q)
    if z is None:
        raise OrbitNotFound(f"Newton's method on the orbit equations did not converge "
                          f"(residual {err:.3g})")
    return system, z


def start_orbit(bell: Bell | None = None, *, lr: float, torque: float, scheme: str | None = None,
                search: float = 60.0, search_step: float = 5.0, t_settle: float = 2400.0,
                options: ContinuationOptions | None = None) -> StartOrbit:
    """The orbit of ``scheme`` at ``(lr, torque)``, found however it can be reached.

    First the constant and quadratic launches from rest at ``(lr, torque)``;
    if neither settles in ``scheme``, the same at torques ``torque +- k
    search_step`` (nearest first, up to ``search``), and from the first one
    that does, continuation in ``T`` back to ``torque``.

    Parameters
    ----------
    bell : Bell, optional
    lr : float
        Yoke offset, m.
    torque : float
        ``T``, N m.
    scheme : str, optional
        Wanted scheme; default: whatever the run from rest settles in.
    search, search_step : float
        Torque range and spacing of the search, N m.
    t_settle : float
        Length of each run from rest, s.
    options : ContinuationOptions, optional
        For the continuation from a searched torque.

    Returns
    -------
    StartOrbit

    Raises
    ------
    OrbitNotFound
        No orbit of ``scheme`` found; the message says what the runs from rest give instead.
    """
    bell = heart_of_lodz() if bell is None else bell
    q = parameter_vector(bell, lr, torque)
    here = _from_rest(bell, lr, torque, t_settle)
    for sched, sch, run in here:
        if sch == (scheme or here[0][1]) and run.status == "ok":
            try:
                system, z = _orbit_of_run(run, q)
            except OrbitNotFound:
                continue
            return StartOrbit(system, z, q, sch, f"{sched} launch from rest at T = {torque:g} N m")
    found = [f"{sched}: {sch}" for sched, sch, _ in here]
    if scheme is None:
        raise OrbitNotFound(f"no periodic orbit at l_r = {lr:g} m, T = {torque:g} N m "
                         f"(from rest: {', '.join(found)})")
    n = math.floor(search / search_step + 1e-9)
    tried = []
    for d in [s * k * search_step for k in range(1, n + 1) for s in (-1, 1)]:
        T1 = torque + d
        if T1 <= 0:
            continue
        for sched, sch, run in _from_rest(bell, lr, T1, t_settle):
            if sch != scheme:
                continue
            tried.append(f"{scheme} at T = {T1:g} ({sched})")
            try:
                system, z = _orbit_of_run(run, parameter_vector(bell, lr, T1))
            except OrbitNotFound:
                continue
            opts = options or ContinuationOptions(step=max(abs(d) / 10, 0.5))
            res = run_branch(bell, parameter_vector(bell, lr, T1), "torque", torque, system, z,
                             scheme=scheme, start_info="", options=opts)
            last = res.points[-1]
            if res.status == "ok" and last.scheme == scheme:
                sys_end = res.systems[last.segment]
                return StartOrbit(sys_end, last.z, q, scheme,
                                  f"{sched} launch from rest at T = {T1:g} N m, continued in T "
                                  f"to {torque:g} N m")
            tried[-1] += f": continuation stopped ({res.message})"
            break
    where = (f"; orbits of {scheme} found at " + "; ".join(tried)) if tried else \
        f"; no run from rest within +-{search:g} N m settles in {scheme}"
    raise OrbitNotFound(f"no {scheme} orbit found at l_r = {lr:g} m, T = {torque:g} N m: from rest "
                     f"the bell settles in {', '.join(found)}{where}")


def continue_orbit(bell: Bell | None = None, *, lr: float, torque: float, to: float,
                   param: str = "torque", scheme: str | None = None, step: float | None = None,
                   options: ContinuationOptions | None = None, start: StartOrbit | None = None,
                   progress=None) -> ContinuationResult:
    """Continue the periodic orbit of ``scheme`` at ``(lr, torque)`` in ``param`` up to ``to``.

    Parameters
    ----------
    bell : Bell, optional
        Default: the reference bell.
    lr : float
        Yoke offset at the start, m.
    torque : float
        ``T`` at the start, N m.
    to : float
        Final value of the parameter (its unit).
    param : str
        ``"torque"`` (N m), ``"lr"`` (m) or a :class:`~bellopt.params.Bell` field.
    scheme : str, optional
        Scheme whose orbit is continued (found by :func:`start_orbit`); default the one from rest.
    step : float, optional
        Largest step in the parameter (overrides ``options.step``).
    options : ContinuationOptions, optional
    start : StartOrbit, optional
        Start from this orbit instead of searching.
    progress : callable, optional
        Called with each :class:`~bellopt.continuation.result.BranchPoint`.

    Returns
    -------
    ContinuationResult

    Raises
    ------
    OrbitNotFound
        No orbit of ``scheme`` near the start (the message names the scheme found instead).
    ParameterError
        Unknown parameter or impossible value.
    """
    bell = heart_of_lodz() if bell is None else bell
    if param not in PARAM_INDEX:
        raise ParameterError(f"unknown continuation parameter {param!r}; one of "
                             f"{', '.join(PARAMETERS)}")
    to = float(to)
    if not math.isfinite(to):
        raise ParameterError(f"the end value must be finite, got {to!r}")
    if param == "lr":
        bell.check_lr(to, where="the end value of l_r")
    elif param != "torque":
        _check_end_bell(bell, param, to)
    opts = options or ContinuationOptions()
    if step is not None:
        opts = ContinuationOptions(**{**opts.__dict__, "step": float(step)})
    if start is None:
        start = start_orbit(bell, lr=lr, torque=torque, scheme=scheme)
    return run_branch(bell, start.q, param, to, start.system, start.z, scheme=start.scheme,
                      start_info=start.info, options=opts, progress=progress)


def _check_end_bell(bell: Bell, param: str, to: float) -> None:
    """Refuse an end value that makes an impossible bell (a cos drive's wavenumber follows
    its zone, :func:`~bellopt.continuation.orbits.with_parameter`)."""
    try:
        bell.replace(**{param: to})
    except ParameterError as exc:
        raise ParameterError(f"the end value {param} = {to:g} is not a possible bell: "
                             f"{exc}") from None


def orbit_at(result: ContinuationResult, index: int = -1) -> PeriodicOrbit:
    """A branch point as the launch optimiser's :class:`~bellopt.orbit.periodic.PeriodicOrbit`.

    Parameters
    ----------
    result : ContinuationResult
    index : int
        Branch point (default the last).
    """
    p = result.points[index]
    q = with_parameter(result.base["bell"], result.base["q0"], result.param, p.value)
    system = result.systems[p.segment]
    return to_periodic_orbit(system, p.z, q, scheme=orbit_scheme(update_phases(system, p.z, q),
                                                                 q[:-1]), residual=p.residual)


def find_orbit(bell: Bell | None = None, *, lr: float, torque: float, target: str | None = None,
               t_settle: float = DEFAULT_AT["settled"], require_stable: bool = True) -> PeriodicOrbit:
    """The target orbit: the attractor reached from rest at constant ``torque``.

    Parameters
    ----------
    bell : Bell, optional
    lr : float
        Yoke offset, m.
    torque : float
        ``T``, N m.
    target : str, optional
        Required scheme; if the constant-torque run from rest settles elsewhere,
        the quadratic launch's attractor is tried too, then the scheme's orbit
        continued in ``T`` from a nearby torque where it is reached from rest
        (:func:`start_orbit`).
    t_settle : float
        Length of the settling run, s (38 min + 2 min by default).
    require_stable : bool
        Refuse an unstable orbit (:class:`OrbitNotFound`).

    Raises
    ------
    OrbitNotFound
    """
    bell = heart_of_lodz() if bell is None else bell
    found = []
    for sched in ("constant", "quadratic"):
        run = simulate(bell, lr=lr, torque=torque, t_end=t_settle, launch=sched)
        if run.status != "ok":
            found.append(f"{sched}: run stopped ({run.status})")
            continue
        c = classify(run)
        found.append(f"{sched} launch settles in {c.scheme}")
        if target is None or c.scheme == target:
            orbit = orbit_from_run(run, scheme=c.scheme)
            if require_stable and not orbit.stable:
                raise OrbitNotFound(
                    f"the {orbit.scheme} orbit at l_r = {lr:g} m, T = {torque:g} N m is unstable "
                    f"(largest Floquet multiplier modulus {np.max(np.abs(orbit.multipliers)):.4g}"
                    " >= 1): refused as a target")
            return orbit
    # Not an attractor from rest: the scheme's orbit may still exist and be stable there
    # (multistability); look for it by continuation from a torque where it is reached.
    try:
        orbit = start_orbit(bell, lr=lr, torque=torque, scheme=target,
                            t_settle=t_settle).periodic_orbit()
    except OrbitNotFound as exc:
        found.append(f"continuation: {exc}")
    else:
        if require_stable and not orbit.stable:
            raise OrbitNotFound(
                f"the {target} orbit at l_r = {lr:g} m, T = {torque:g} N m (found by "
                f"continuation) is unstable (largest Floquet multiplier modulus "
                f"{np.max(np.abs(orbit.multipliers)):.4g} >= 1): refused as a target")
        return orbit
    raise OrbitNotFound(f"target {target!r} is not the attractor at l_r = {lr:g} m, "
                      f"T = {torque:g} N m ({'; '.join(found)}); choose (l_r, T) in the "
                      f"{target} cell of the scheme diagram or omit the target")
