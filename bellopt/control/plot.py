"""Figure of a closed-loop launch (consumes a :class:`ClosedLoopResult`)."""
from __future__ import annotations

import textwrap

import numpy as np

__all__ = ["plot_closed_loop", "plot_zone_switch"]


def plot_closed_loop(res, controller, parameters=None):
    """Received amplitudes, the bell's speed at the zone exits, the estimates.

    Parameters
    ----------
    res : ClosedLoopResult
        With its simulation result ``res.run``.
    controller : ClosedLoopLaunch
    parameters : dict, optional
        ``{name: {"assumed", "learnt", "true"}}``: written under the estimates.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 8), layout="constrained")
    ax1, ax2, ax3 = fig.subplots(3, 1, sharex=True)
    rows = res.schedule.rows
    t_end = (rows[-1][1] if rows else 0.0) + 20.0
    if np.isfinite(res.transient_time):
        t_end = max(t_end, res.transient_time + 10.0)
    for a, b, amp in rows:
        ax1.plot([a, b], [amp, amp], color="C0")
    ax1.set_ylabel("received amplitude, N m")
    # wrapped: a long label and message ran off the figure's edge
    ax1.set_title(textwrap.fill(f"{res.label}: {res.message}", 110), fontsize=9)
    ex = res.run.events.select("zone_exit").window(0.0, t_end)
    ax2.plot(ex.t, np.abs(ex.x_before[:, 2]), ".", ms=4, label="bell |w1| at zone exits")
    if np.isfinite(res.transient_time):
        ax2.axvline(res.transient_time, color="k", lw=0.8, ls="--", label="transient time")
    ax2.set_ylabel("rad/s")
    ax2.legend(fontsize=8)
    ts = [p["t"] for p in res.pushes]
    prior = dict(zip(controller.estimator.parameters, controller.estimator.prior))
    for name in controller.estimator.parameters:
        if name == "lr":
            v = [(p["estimates"][name] - controller.lr) / prior[name] for p in res.pushes]
        elif name == "torque_gain":
            v = [(p["estimates"][name] - 1.0) / prior[name] for p in res.pushes]
        else:
            nom = getattr(controller.bell, name)
            v = [(p["estimates"][name] / nom - 1.0) / prior[name] for p in res.pushes]
        ax3.plot(ts, v, ".-", ms=3, label=name)
    ax3.set_ylabel("estimate - nominal, prior spreads")
    if parameters:
        ax3.set_title(textwrap.fill("assumed -> learnt (true): " + "; ".join(
            f"{k} {v['assumed']:.4g} -> {v['learnt']:.4g} ({v['true']:.4g})"
            for k, v in parameters.items()), 130), fontsize=7)
    ax3.set_xlabel("t, s")
    ax3.legend(fontsize=7, ncol=3)
    ax3.set_xlim(0, t_end)
    return fig


def plot_zone_switch(res):
    """Commanded amplitude per push and the measured zone-crossing times.

    Parameters
    ----------
    res : ZoneSwitchResult

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 6), layout="constrained")
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    rows = res.commanded
    t_end = (rows[-2][1] if len(rows) > 1 else 0.0) + 20.0
    if np.isfinite(res.transient_time):
        t_end = max(t_end, res.transient_time + 10.0)
    for a, b, amp in rows:
        ax1.plot([a, min(b, t_end)], [amp, amp], color="C0")
    ax1.set_ylabel("commanded amplitude, N m")
    ax1.set_title(textwrap.fill(f"{res.label}: {res.message}", 110), fontsize=9)
    p = [q for q in res.pushes if np.isfinite(q["tau"])]
    ax2.plot([q["t"] for q in p], [q["tau"] for q in p], ".", ms=4,
             label="measured crossing time (with the switch noise)")
    ax2.plot([q["t"] for q in p], [q["tau_nom"] for q in p], "-", lw=0.8,
             label="nominal bell's")
    if np.isfinite(res.transient_time):
        ax2.axvline(res.transient_time, color="k", lw=0.8, ls="--", label="transient time")
    ax2.set_ylabel("zone crossing, s")
    ax2.set_xlabel("t, s")
    ax2.legend(fontsize=8)
    ax2.set_xlim(0, t_end)
    return fig
