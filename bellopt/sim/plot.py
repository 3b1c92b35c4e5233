"""Figures of simulation results (the only analysis-side module that imports matplotlib).

The functions here only *consume* results: they never simulate or classify.
They draw on a :class:`matplotlib.figure.Figure` created without pyplot, so
they work on any backend (and headless); to show a figure interactively pass
one made by pyplot, e.g. ``plot_motion(res, fig=plt.figure())``.
"""
from __future__ import annotations

import math

import numpy as np

from ..params import ParameterError
from ..schemes import SCHEME_NAMES
from .events import CONTACT_KINDS, EVENT_KINDS

__all__ = ["plot_motion", "motion_window"]

_TRAJ = dict(color="0.25", lw=0.8)
_SIDE_STYLE = {
    +1: dict(marker="o", color="tab:red", label=r"impact, side +1 ($\varphi_2-\varphi_1=+\alpha$)"),
    -1: dict(marker="s", color="tab:blue", label=r"impact, side $-1$ ($\varphi_2-\varphi_1=-\alpha$)"),
}
_STICK_STYLE = dict(marker="D", color="tab:purple", label="stick (clapper comes to rest on the bell)")
_RELEASE_STYLE = dict(marker="^", color="tab:green", label="release (clapper leaves the bell)")


def motion_window(result, window: float = 20.0):
    """The trajectory over the last ``window`` seconds, velocity jumps included.

    The dense samples of ``result`` in ``[t_end - window, t_end]`` are merged
    with the exact states just before and just after every impact and stick,
    so that lines drawn through the points show each jump where it happens
    (at a fixed position, as a vertical step in a phase portrait).

    Parameters
    ----------
    result : SimulationResult
        A run with dense samples over the window (``sample_rate``, ``sample_from``).
    window : float
        Length of the window at the end of the run, s.

    Returns
    -------
    t : ndarray, shape (n,)
    x : ndarray, shape (n, 4)
    events : EventLog
        Every event in the window.
    """
    t_s = np.asarray(result.sample_t, dtype=float)
    x_s = np.asarray(result.sample_x, dtype=float)
    if t_s.size == 0:
        raise ParameterError("the result has no dense samples: simulate with sample_rate=...")
    if not (isinstance(window, (int, float)) and math.isfinite(window) and window > 0):
        raise ParameterError(f"window must be a positive number of seconds, got {window!r}")
    t1 = float(result.t)
    t0 = max(0.0, t1 - float(window))
    keep = t_s >= t0
    t_s, x_s = t_s[keep], x_s[keep]
    if t_s.size == 0:
        raise ParameterError(f"no dense samples in the last {window:g} s of the run")
    events = result.events.window(t0, t1)
    jumps = events.select(*CONTACT_KINDS)
    # order: samples and jump states by time; at equal times before-state precedes after-state
    t_all = np.concatenate([t_s, jumps.t, jumps.t])
    x_all = np.concatenate([x_s, jumps.x_before, jumps.x_after])
    rank = np.concatenate([np.ones(len(t_s)), np.zeros(len(jumps)), 2 * np.ones(len(jumps))])
    order = np.lexsort((rank, t_all))
    return t_all[order], x_all[order], events


def _mark(ax, events, xcol, ycol, *, use_time=False, size=18):
    """Scatter the before-event states of impacts (by side), sticks and releases."""
    imp = events.select("impact")
    for side, style in _SIDE_STYLE.items():
        sel = imp.side == side
        if np.any(sel):
            xs = imp.t[sel] if use_time else imp.x_before[sel, xcol]
            ax.scatter(xs, imp.x_before[sel, ycol], s=size, zorder=3, linewidths=0.6,
                       edgecolors="black", **style)
    for kinds, style in ((("stick",), _STICK_STYLE), (("release",), _RELEASE_STYLE)):
        ev = events.select(*kinds)
        if len(ev):
            xs = ev.t if use_time else ev.x_before[:, xcol]
            ax.scatter(xs, ev.x_before[:, ycol], s=size, zorder=4, linewidths=0.6,
                       edgecolors="black", **style)


def _title(result, classification, t0):
    lr, torque = float(result.lr), float(result.torque)
    bell = getattr(getattr(result, "bell", None), "name", "") or "bell"
    sched = getattr(getattr(result, "schedule", None), "name", "constant")
    line1 = (f"{bell}:  $l_r$ = {lr:g} m,  $T$ = {torque:g} N m,  launch: {sched},  "
             f"t = {t0:g}\u2013{float(result.t):g} s")
    if classification is None:
        return line1
    scheme = getattr(classification, "scheme", None)
    judge = getattr(classification, "judge", None)
    line2 = f"scheme: {scheme}"
    if scheme in SCHEME_NAMES:
        line2 += f" ({SCHEME_NAMES[scheme]})"
    if judge:
        line2 += f", judged {judge}"
    period = getattr(classification, "period", None)
    if isinstance(period, (int, float)) and math.isfinite(period) and period > 0:
        line2 += f", period {period:.4g} s"
    return line1 + "\n" + line2


def plot_motion(result, *, window: float = 20.0, classification=None, fig=None):
    """The four panels the paper shows for a ringing scheme.

    (a) the bell's phase portrait ``(phi1, w1)``; (b) the clapper's phase
    portrait ``(phi2, w2)``; (c) the configuration plane ``(phi1, phi2)`` with
    the impact lines ``phi2 - phi1 = +-alpha`` (the region beyond them, where
    the clapper would be inside the bell wall, is shaded); (d) the clapper's
    velocity ``w2`` against time. Impacts are marked at their before-impact
    states (colour and shape by side), as are sticks and releases.

    Parameters
    ----------
    result : SimulationResult
        Must have dense samples (``simulate(..., sample_rate=...)``) covering
        the window.
    window : float
        Length of the plotted stretch at the end of the run, s.
    classification : Classification, optional
        Its scheme, judge and period go into the title.
    fig : matplotlib.figure.Figure, optional
        Figure to draw on (cleared first); default a new 11 x 8.5 in figure.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    t, x, events = motion_window(result, window)
    t0 = float(t[0])
    if fig is None:
        fig = Figure(figsize=(11, 8.5), layout="constrained")
        fig.get_layout_engine().set(w_pad=0.12, h_pad=0.06)
    else:
        fig.clear()
    axs = fig.subplots(2, 2)
    (a_bell, a_clap), (a_conf, a_w2) = axs
    phi1, phi2, w1, w2 = x.T

    a_bell.plot(phi1, w1, **_TRAJ)
    _mark(a_bell, events, 0, 2)
    a_bell.set(xlabel=r"bell angle $\varphi_1$ [rad]", ylabel=r"bell velocity $\omega_1$ [rad/s]",
               title="(a) bell: phase portrait")

    a_clap.plot(phi2, w2, **_TRAJ)
    _mark(a_clap, events, 1, 3)
    a_clap.set(xlabel=r"clapper angle $\varphi_2$ [rad]",
               ylabel=r"clapper velocity $\omega_2$ [rad/s]",
               title="(b) clapper: phase portrait")

    alpha = float(result.bell.alpha)
    _configuration_panel(a_conf, phi1, phi2, alpha, events)

    a_w2.plot(t, w2, **_TRAJ)
    _mark(a_w2, events, None, 3, use_time=True)
    a_w2.axhline(0.0, color="0.6", lw=0.6, zorder=0)
    a_w2.set(xlabel="time $t$ [s]", ylabel=r"clapper velocity $\omega_2$ [rad/s]",
             title=r"(d) clapper velocity against time")
    a_w2.set_xlim(t0, float(result.t))

    for ax in axs.flat:
        ax.grid(True, color="0.9", lw=0.6)
        ax.set_axisbelow(True)
    # angles in degrees next to radians
    for ax, which in ((a_bell, "x"), (a_clap, "x"), (a_conf, "x"), (a_conf, "y")):
        _degree_axis(ax, which)
    _legends(fig, events, alpha)
    fig.suptitle(_title(result, classification, t0))
    return fig


def _configuration_panel(ax, phi1, phi2, alpha: float, events) -> None:
    """Panel (c): the configuration plane, its impact lines and the region beyond them."""
    ax.plot(phi1, phi2, **_TRAJ)
    xl = 1.15 * max(float(np.max(np.abs(phi1))), 0.05)
    yl = 1.15 * max(float(np.max(np.abs(phi2))), 0.05)
    span = np.array([-xl, xl])
    for s in (+1, -1):
        ax.plot(span, span + s * alpha, color="black", lw=1.2, ls="--", zorder=2)
        ax.fill_between(span, span + s * alpha, span + s * (alpha + 4 * (xl + yl)),
                        color="0.88", zorder=0, lw=0)
    _mark(ax, events, 0, 1)
    ax.set(xlim=(-xl, xl), ylim=(-yl, yl),
           xlabel=r"bell angle $\varphi_1$ [rad]", ylabel=r"clapper angle $\varphi_2$ [rad]",
           title=r"(c) configuration plane, impact lines $|\varphi_1-\varphi_2|=\alpha$")


def _degree_axis(ax, which: str) -> None:
    """A secondary axis in degrees on the top (``"x"``) or the right (``"y"``)."""
    if which == "x":
        sec = ax.secondary_xaxis("top", functions=(np.degrees, np.radians))
        sec.set_xlabel("deg", fontsize=7)
    else:
        sec = ax.secondary_yaxis("right", functions=(np.degrees, np.radians))
        sec.set_ylabel("deg", fontsize=7)
    sec.tick_params(labelsize=7)


def _legends(fig, events, alpha: float) -> None:
    """The figure's two legends: the lines, and the markers of the events present."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    lines = [Line2D([], [], **_TRAJ, label="trajectory (samples joined to the exact impact states)"),
             Line2D([], [], color="black", lw=1.2, ls="--",
                    label=rf"impact lines $|\varphi_1-\varphi_2|=\alpha$ ($\alpha$ = {alpha:.4g} rad"
                    rf" = {np.degrees(alpha):.2f} deg)"),
             Patch(facecolor="0.88", edgecolor="none",
                   label=r"$|\varphi_2-\varphi_1|>\alpha$: clapper would be inside the bell wall")]
    present = set(EVENT_KINDS[k] for k in np.unique(events.kind))
    imp_sides = set(events.select("impact").side.tolist())
    markers = [_marker_handle(Line2D, style) for side, style in _SIDE_STYLE.items()
               if side in imp_sides]
    if "stick" in present:
        markers.append(_marker_handle(Line2D, _STICK_STYLE))
    if "release" in present:
        markers.append(_marker_handle(Line2D, _RELEASE_STYLE))
    if not markers:
        markers.append(Line2D([], [], ls="none", label="no impacts in this window"))
    common = dict(frameon=False, fontsize="small", title_fontsize="small", alignment="left")
    fig.legend(handles=lines, loc="outside lower left", title="lines", **common)
    fig.legend(handles=markers, loc="outside lower right", ncols=2 if len(markers) > 2 else 1,
               title="markers: state just before the event", **common)


def _marker_handle(Line2D, style):
    return Line2D([], [], ls="none", marker=style["marker"], markerfacecolor=style["color"],
                  markeredgecolor="black", markeredgewidth=0.6, markersize=6, label=style["label"])
