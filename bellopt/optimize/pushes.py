"""Launch schedules of the optimiser's comparisons, and push tables to time tables.

- :func:`energy_pumping`: the full-torque launch: ``A_max`` until the bell's
  energy at a zone exit reaches the target orbit's energy there, then ``T``.
- :func:`schedule_from_pushes`: an amplitude per push (from the NLP) as a
  :class:`~bellopt.sim.PiecewiseConstant` time table for replay. Each
  row spans from the middle of the motor-off stretch before the push (or
  from the motor reversal that starts it) to the same point after it, so a
  small timing difference between the NLP and the replay changes nothing.
"""
from __future__ import annotations

import numpy as np

from ..params import ParameterError
from ..sim.model import build_model
from ..sim.schedules import PiecewiseConstant
from ..sim.simulator import simulate

__all__ = ["energy_pumping", "schedule_from_pushes", "push_amplitudes"]

#: How long after the launch's last zone exit its last row ends, s (the bell
#: is outside the motor zone then, so the exact value does not matter).
TAIL = 0.1


def energy_pumping(bell, *, lr: float, torque: float, amax: float, orbit, t_max: float = 900.0):
    """The full-torque energy-pumping launch as a time table.

    Parameters
    ----------
    bell : Bell
    lr : float
        Yoke offset ``l_r``, m.
    torque : float
        Nominal motor torque ``T`` after the launch, N m.
    amax : float
        Launch amplitude ``A_max``, N m.
    orbit : PeriodicOrbit
        The target; its energy at each zone exit ends the launch.
    t_max : float
        Longest launch simulated, s.

    Returns
    -------
    schedule : PiecewiseConstant
        ``A_max`` from 0 to the switch time, then ``T``.
    t_switch : float
        The zone exit at which the target energy was first reached, s (NaN if never).

    Raises
    ------
    ParameterError
        ``amax`` so large that the run driven at it stops (the integrator's step falls
        below round-off).
    """
    m = build_model()
    p = bell.vector(lr)
    target = {s: float(sum(m.energy(x, p))) for s, x in orbit.zone_exits.items()}
    run = simulate(bell, lr=lr, torque=amax, t_end=t_max, options=None)
    if run.status != "ok":  # not "never reaches the energy": the drive itself is impossible
        raise ParameterError(f"amax = {amax:g} N m: the bell driven at it cannot be simulated "
                             f"({run.message}); lower amax")
    ex = run.events.select("zone_exit")
    t_switch = float("nan")
    for i in range(len(ex)):
        e = float(sum(m.energy(ex.x_before[i], p)))
        if e >= target.get(int(ex.side[i]), min(target.values())):
            t_switch = float(ex.t[i])
            break
    if not np.isfinite(t_switch):
        return PiecewiseConstant(((0.0, t_max, float(amax)),)), t_switch
    return PiecewiseConstant(((0.0, t_switch + TAIL, float(amax)),)), t_switch


def push_amplitudes(phases, schedule, torque: float, lr: float) -> np.ndarray:
    """Amplitude of each push under ``schedule``, N m.

    Parameters
    ----------
    phases : list of Phase
        Phases of a launch with their start times and durations.
    schedule : Schedule
    torque : float
        Nominal motor torque ``T``, N m.
    lr : float
        Yoke offset ``l_r``, m.

    Returns
    -------
    ndarray, shape (n_pushes,)
        The amplitude in the middle of each push, N m.
    """
    n = max(ph.push for ph in phases) + 1
    out = np.full(n, float(torque))
    seen = set()
    for ph in phases:
        if ph.push >= 0 and ph.push not in seen:
            seen.add(ph.push)
            out[ph.push] = float(schedule.amplitude(ph.t0 + 0.5 * ph.duration, torque, lr))
    return out


def schedule_from_pushes(phases, t_starts, durations, amps) -> PiecewiseConstant:
    """Time table of the push amplitudes.

    Parameters
    ----------
    phases : list of Phase
    t_starts, durations : array_like, shape (n_phases,)
        Phase start times and durations (the NLP's), s.
    amps : array_like, shape (n_pushes,)
        N m.
    """
    first, last = {}, {}
    for i, ph in enumerate(phases):
        if ph.push >= 0:
            first.setdefault(ph.push, i)
            last[ph.push] = i
    order = sorted(first)
    rows = []
    t_end_launch = float(t_starts[-1] + durations[-1])
    for k, j in enumerate(order):
        i0, i1 = first[j], last[j]
        if k == 0:
            a = 0.0
        elif i0 > 0 and phases[i0 - 1].push >= 0:
            a = float(t_starts[i0])  # a motor reversal (or an impact) starts the push
        else:
            # middle of the motor-off stretch since the previous push ended
            prev_end = last[order[k - 1]]
            a = 0.5 * (float(t_starts[prev_end] + durations[prev_end]) + float(t_starts[i0]))
        if k + 1 < len(order):
            n0 = first[order[k + 1]]
            if n0 == i1 + 1:
                b = float(t_starts[n0])
            else:
                b = 0.5 * (float(t_starts[i1] + durations[i1]) + float(t_starts[n0]))
        else:
            b = t_end_launch + TAIL
        rows.append((a, b, float(amps[j])))
    return PiecewiseConstant(tuple(rows))
