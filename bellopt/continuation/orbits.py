"""One orbit of a phase sequence: Newton's method, its scheme, its phases from a short run.

Helpers shared by the continuation, the start search and the simulation checks.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..orbit.periodic import OrbitNotFound, PeriodicOrbit, period_phases
from ..orbit.phases import orbit_scheme
from ..params import PARAM_ORDER, Bell, motor_wavenumber
from ..sim.model import build_model
from ..sim.simulator import LEAN, simulate
from .system import PARAM_INDEX, PhaseSystem, build_system

__all__ = [
    "amplitudes",
    "bell_and_design",
    "newton",
    "along",
    "follows_zone",
    "parameter_vector",
    "with_parameter",
    "phases_by_simulation",
    "start_offset",
    "start_state",
    "system_from_phases",
    "to_periodic_orbit",
    "update_phases",
]


def parameter_vector(bell: Bell, lr: float, torque: float) -> np.ndarray:
    """``q = (p[15], T)``, shape (16,): the model's parameters and the torque amplitude.

    Parameters
    ----------
    bell : Bell
    lr : float
        Yoke offset, m.
    torque : float
        ``T``, N m.
    """
    return np.append(bell.vector(lr), float(torque))


def follows_zone(bell: Bell, param: str) -> bool:
    """Whether continuing ``param`` moves the wavenumber with it: the zone of a cos drive
    keeps its profile (the push vanishing at the zone's edges), as :meth:`Bell.replace` does."""
    return param == "motor_zone" and bell.cos_profile


def with_parameter(bell: Bell, q0, param: str, value: float) -> np.ndarray:
    """``q0`` with the continued parameter at ``value`` (a followed zone's wavenumber too).

    Parameters
    ----------
    bell : Bell
        The branch's base bell (whether its zone is followed).
    q0 : ndarray, shape (16,)
    param : str
    value : float
        In the parameter's unit.
    """
    q = np.array(q0, dtype=float)
    q[PARAM_INDEX[param]] = value
    if follows_zone(bell, param):
        q[PARAM_INDEX["motor_wavenumber"]] = motor_wavenumber(float(value), "cos")
    return q


def along(bell: Bell, q0, param: str, value: float):
    """How ``q`` moves with the continued parameter at ``value``: its index, or for a
    followed zone the derivative of :func:`with_parameter` in ``value``, shape (16,)."""
    k = PARAM_INDEX[param]
    if not follows_zone(bell, param):
        return k
    seed = np.zeros(len(q0))
    seed[k] = 1.0
    seed[PARAM_INDEX["motor_wavenumber"]] = -math.pi / (2.0 * float(value) ** 2)
    return seed


def bell_and_design(bell: Bell, q) -> tuple:
    """The bell, ``l_r`` (m) and ``T`` (N m) of a parameter vector (validated).

    Parameters
    ----------
    bell : Bell
        The bell whose fields ``q`` may change.
    q : ndarray, shape (16,)
    """
    changes = {n: float(q[i]) for i, n in enumerate(PARAM_ORDER[:-1])
               if float(q[i]) != getattr(bell, n)}
    if "motor_zone" in changes:  # q's wavenumber, not one Bell.replace would make follow the zone
        changes["motor_wavenumber"] = float(q[PARAM_INDEX["motor_wavenumber"]])
    b = bell.replace(**changes) if changes else bell
    return b, b.check_lr(float(q[PARAM_INDEX["lr"]])), float(q[PARAM_INDEX["torque"]])


def newton(system: PhaseSystem, z0, q, *, tol: float = 1e-10, max_iter: int = 12):
    """Solve the orbit equations at fixed parameters by Newton's method.

    Parameters
    ----------
    system : PhaseSystem
    z0 : ndarray, shape (5 n,)
        Initial guess.
    q : ndarray, shape (16,)
    tol : float
        Max-norm of the residual at convergence.
    max_iter : int

    Returns
    -------
    z : ndarray or None
        The solution, None if Newton failed (diverged, nonfinite, too many iterations).
    residual : float
        Max-norm of the last residual.
    """
    z = np.asarray(z0, float).copy()
    err = math.inf
    for _ in range(max_iter):
        r, Jz, _ = system.jacobians(z, q, PARAM_INDEX["torque"])
        err = float(np.max(np.abs(r)))
        if not np.isfinite(err) or err > 1e3:
            return None, err
        if err < tol:
            return z, err
        try:
            z = z - np.linalg.solve(Jz, r)
        except np.linalg.LinAlgError:
            z = z - np.linalg.lstsq(Jz, r, rcond=None)[0]
    err = float(np.max(np.abs(system.residual(z, q))))
    return (z, err) if err < tol else (None, err)


def amplitudes(traj) -> tuple:
    """Largest ``|phi1|`` and ``|phi2|`` over an orbit's trajectory samples, rad.

    Parameters
    ----------
    traj : list of ndarray
        As :meth:`PhaseSystem.trajectory`.
    """
    X = np.vstack(traj)
    return float(np.max(np.abs(X[:, 0]))), float(np.max(np.abs(X[:, 1])))


def update_phases(system: PhaseSystem, z, q) -> list:
    """The system's phases with their states, durations and end states set from solution ``z``
    (so the launch optimiser's guesses and the falling/flying test see this orbit).

    Parameters
    ----------
    system : PhaseSystem
    z : ndarray
        A solution of ``system``.
    q : ndarray, shape (16,)
    """
    Y, D = system.unpack(z)
    traj = system.trajectory(z, q)
    out, t = [], 0.0
    for i, ph in enumerate(system.phases):
        out.append(replace(ph, t0=t, duration=float(D[i]), x0=tuple(map(float, Y[i])),
                           x1=tuple(map(float, traj[i][-1]))))
        t += float(D[i])
    return out


def to_periodic_orbit(system: PhaseSystem, z, q, *, scheme: str | None = None,
                      residual: float = math.nan) -> PeriodicOrbit:
    """The solution as the launch optimiser's :class:`~bellopt.orbit.periodic.PeriodicOrbit`.

    Parameters
    ----------
    system : PhaseSystem
    z : ndarray
        A solution of ``system``.
    q : ndarray, shape (16,)
    scheme : str, optional
        Default: named from the orbit's impacts.
    residual : float
        Reported Newton residual.
    """
    Y, D = system.unpack(z)
    phases = update_phases(system, z, q)
    mu = system.multipliers(z, q)
    m = build_model()
    zone_exits, energies = {}, []
    for i, ph in enumerate(phases):
        if ph.end == "zone_exit":
            zone_exits[ph.end_side] = Y[(i + 1) % len(phases)].copy()
        Tk, V = m.energy(Y[i], q[:-1])
        energies.append(float(Tk + V))
    return PeriodicOrbit(
        scheme=orbit_scheme(phases, q[:-1]) if scheme is None else scheme, lr=float(q[PARAM_INDEX["lr"]]),
        torque=float(q[-1]), phases=phases, states=Y.copy(), durations=D.copy(),
        period=float(D.sum()), multipliers=mu, stable=bool(np.max(np.abs(mu)) < 1.0),
        residual=residual, iterations=0, monodromy=system.monodromy(z, q), zone_exits=zone_exits,
        energy=(float(min(energies)), float(max(energies))))


def start_state(system: PhaseSystem, z, q) -> np.ndarray:
    """A state on the orbit in the middle of phase 0 (away from every guard), shape (4,):
    a simulation started there begins on the orbit with the right discrete state.

    Parameters
    ----------
    system : PhaseSystem
    z : ndarray
        A solution of ``system``.
    q : ndarray, shape (16,)
    """
    X = system.trajectory(z, q)[0]
    return X[system.n_calls[0] // 2].copy()


def start_offset(system: PhaseSystem, z) -> float:
    """Time from the start of phase 0 to :func:`start_state`, s.

    Parameters
    ----------
    system : PhaseSystem
    z : ndarray
        A solution of ``system``.
    """
    _, D = system.unpack(z)
    k = system.n_calls[0]
    return float(D[0]) * (k // 2) / k


def phases_by_simulation(bell: Bell, lr: float, torque: float, x_start, period: float, side: int,
                         *, periods: float = 2.2) -> list:
    """The phase sequence of one period of the motion started at ``x_start``.

    Simulates ``periods`` periods at constant torque and returns the phases of the last
    period ending at a zone exit on edge ``side`` (see :func:`~bellopt.orbit.periodic.period_phases`).

    Parameters
    ----------
    bell : Bell
    lr : float
        m.
    torque : float
        N m.
    x_start : array_like, shape (4,)
        Start state (free flight), rad and rad/s.
    period : float
        Expected period, s.
    side : int
        Zone edge of the section, +1 or -1.
    periods : float
        Length of the run in periods.

    Raises
    ------
    OrbitNotFound
        If the run stops or the bell leaves the motor zone too rarely.
    """
    run = simulate(bell, lr=lr, torque=torque, t_end=periods * period, x0=x_start,
                   options=LEAN)
    if run.status != "ok":
        raise OrbitNotFound(f"the run from the orbit stopped: {run.message}")
    return period_phases(run.events, period, side=side)


def system_from_phases(phases) -> tuple:
    """System and initial guess ``z`` of a list of phases read off a simulation.

    Parameters
    ----------
    phases : list of Phase
    """
    system = build_system(phases)
    z = system.pack([ph.x0 for ph in phases], [ph.duration for ph in phases])
    return system, z
