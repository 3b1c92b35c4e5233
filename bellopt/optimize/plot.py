"""Figures of the launch optimiser (consume results; compute nothing).

- :func:`plot_comparison`: the amplitude schedules ``A(t)`` of the compared
  launches and the bell's amplitude (``|phi1|`` at its turning points)
  against time, with each launch's transient time marked.
- :func:`plot_launch`: one optimised launch: amplitude per push and the
  replay's bell amplitude.
"""
from __future__ import annotations

import math

import numpy as np

from ..classify import DEFAULT_AT

__all__ = ["plot_comparison", "plot_launch"]

# one colour per launch kind, so that a comparison of up to eight never repeats one
_COLOURS = {"constant": "0.5", "quadratic": "tab:blue", "energy_pumping": "tab:orange",
            "optimised": "tab:green", "robust_open_loop": "tab:purple",
            "zone_switch": "tab:brown", "switch_closed_loop": "tab:pink",
            "closed_loop": "tab:red"}


def _figure(nrows):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 3.2 * nrows), layout="constrained")
    return fig, [fig.add_subplot(nrows, 1, i + 1) for i in range(nrows)]


def _amp_curve(schedule, torque, lr, t_max):
    t = np.linspace(0.0, t_max, 4000)
    breaks, _ = schedule.pieces(torque, lr)
    t = np.unique(np.concatenate([t, breaks[breaks <= t_max], breaks[breaks <= t_max] - 1e-9]))
    t = t[t >= 0]
    return t, schedule.amplitude(t, torque, lr)


def plot_comparison(comparison: dict, *, t_max: float | None = None):
    """Figure of :func:`bellopt.optimize.compare.compare_launches`'s output.

    Parameters
    ----------
    comparison : dict
        What ``compare_launches`` returns (``rows``, ``lr``, ``torque``, ``target``, ``amax``).
    t_max : float, optional
        End of the time axis, s; default a little beyond the slowest transient.

    Returns
    -------
    matplotlib.figure.Figure
        The amplitude schedules (top) and the bell's amplitude at its turns (bottom).
    """
    rows = comparison.rows
    torque, lr = comparison.torque, comparison.lr
    ttr = [r["transient_time"] for r in rows if math.isfinite(r["transient_time"])]
    if t_max is None:
        t_max = min(max(ttr + [60.0]) * 1.15, DEFAULT_AT["settled"])
    fig, (ax1, ax2) = _figure(2)
    for r in rows:
        if r["schedule"] is None:
            continue
        c = _COLOURS.get(r["launch"], None)
        t, A = _amp_curve(r["schedule"], torque, r.get("lr", lr), t_max)
        ax1.plot(t, A, color=c, lw=1.2, label=r["launch"].replace("_", " "), drawstyle="default")
        ax2.plot(r["turn_t"], r["turn_amplitude"], ".", ms=2.5, color=c,
                 label=f"{r['launch'].replace('_', ' ')} (transient {r['transient_time']:.1f} s)")
        if math.isfinite(r["transient_time"]):
            for ax in (ax1, ax2):
                ax.axvline(r["transient_time"], color=c, ls="--", lw=0.8)
    ax1.set_xlim(0, t_max)
    ax2.set_xlim(0, t_max)
    ax1.set_ylabel("motor amplitude A (N m)")
    ax2.set_ylabel("bell amplitude |phi1| at turns (rad)")
    ax2.secondary_yaxis("right", functions=(np.degrees, np.radians)).set_ylabel("deg")
    ax2.set_xlabel("time (s)")
    ax1.set_title(f"launches onto {comparison.target}: l_r = {lr:g} m, T = {torque:g} N m, "
                  f"A_max = {comparison.amax:g} N m")
    ax1.legend(fontsize=8, loc="upper right")
    ax2.legend(fontsize=8, loc="lower right")
    return fig


def plot_launch(result, replay_result=None):
    """Figure of a :class:`~bellopt.optimize.LaunchResult` and its replay.

    Parameters
    ----------
    result : LaunchResult
    replay_result : SimulationResult, optional
        A simulation of the launch (shows the bell's motion).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, (ax1, ax2) = _figure(2)
    if result.schedule is not None:
        rows = result.schedule.rows
        for a, b, amp in rows:
            ax1.hlines(amp, a, b, color="tab:green")
        ax1.axhline(result.torque, color="0.5", ls=":", lw=0.8, label="T")
        amax = result.settings.amax if result.settings is not None else np.nan
        ax1.axhline(amax, color="tab:red", ls=":", lw=0.8, label="A_max")
        ax1.legend(fontsize=8)
    ax1.set_ylabel("amplitude per push (N m)")
    ax1.set_title(f"optimised launch onto {result.target}: {result.status}, "
                  f"NLP {result.objective:.2f} s, simulated transient {result.transient_time:.2f} s")
    if replay_result is not None:
        ev = replay_result.events.select("bell_turn", "motor_reverse")
        ax2.plot(ev.t, np.abs(ev.x_before[:, 0]), ".", ms=3, color="tab:green")
        if math.isfinite(result.transient_time):
            ax2.axvline(result.transient_time, color="tab:green", ls="--", lw=0.8)
        ax2.set_xlim(0, max(60.0, 1.5 * (result.transient_time if math.isfinite(
            result.transient_time) else 40.0)))
    ax2.set_ylabel("bell amplitude |phi1| at turns (rad)")
    ax2.secondary_yaxis("right", functions=(np.degrees, np.radians)).set_ylabel("deg")
    ax2.set_xlabel("time (s)")
    return fig
