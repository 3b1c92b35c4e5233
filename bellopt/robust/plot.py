"""Figure of a robustness evaluation (consumes a result; computes nothing).

:func:`plot_robustness`: per launch, the transient time on every plant of the
set (dots), the median and 95th percentile (bars), the nominal plant
(diamond), the plants that miss the target (crosses at the right edge, with
their count) and the "robust" limits (1.5x nominal, 120 s).
"""
from __future__ import annotations

import math

import numpy as np

from .evaluate import ROBUST_LIMIT, ROBUST_RATIO

__all__ = ["plot_robustness"]


def plot_robustness(result, *, title: str | None = None):
    """Transient-time distribution per launch.

    Parameters
    ----------
    result : RobustnessResult
        From :func:`bellopt.robust.evaluate_launches`.
    title : str, optional
        Default: target, ``l_r``, ``T`` and the plant count.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    rows = result.rows
    names = [s.launch for s in result.summaries]
    fig = Figure(figsize=(9, 0.7 * len(names) + 1.8), layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    finite = [r["transient_time"] for r in rows if math.isfinite(r["transient_time"])]
    hi = max(finite + [ROBUST_LIMIT]) * 1.6
    lo = max(1.0, min(finite + [ROBUST_LIMIT]) / 1.6)
    rng = np.random.default_rng(0)  # fixed jitter: the same result gives the same figure
    for i, s in enumerate(result.summaries):
        t = np.array([r["transient_time"] for r in rows if r["launch"] == s.launch and r["in_set"]])
        ok = np.isfinite(t)
        y = i + 0.25 * (rng.random(len(t)) - 0.5)
        ax.plot(t[ok], y[ok], ".", ms=4, color="tab:blue", alpha=0.7)
        if (~ok).any():
            ax.plot(np.full((~ok).sum(), hi / 1.1), y[~ok], "x", color="tab:red", ms=5)
            k = s.n_no_target_orbit
            ax.text(hi / 1.2, i, f"{(~ok).sum()} missed" + (f" ({k}: no target orbit)" if k
                                                             else ""),
                    va="center", ha="right", fontsize=7, color="tab:red")
        for v, w in ((s.median, 2.0), (s.p95, 1.0)):
            if math.isfinite(v):
                ax.plot([v, v], [i - 0.3, i + 0.3], color="k", lw=w)
        if math.isfinite(s.nominal):
            ax.plot(s.nominal, i, "D", color="tab:green", ms=6)
            ax.plot([ROBUST_RATIO * s.nominal] * 2, [i - 0.35, i + 0.35], ":", color="tab:green")
    ax.axvline(ROBUST_LIMIT, color="tab:red", ls="--", lw=0.8)
    ax.set_xscale("log")
    ax.set_xlim(lo, hi)
    ax.set_ylim(-0.6, len(names) - 0.4)
    ax.set_yticks(range(len(names)), [s.launch.replace("_", " ") + ("\n(robust)" if s.robust
                                                                     else "")
                                      for s in result.summaries], fontsize=8)
    ax.invert_yaxis()
    ax.set_xlabel("transient time (s, log scale)")
    from matplotlib.lines import Line2D

    ax.legend(handles=[Line2D([], [], ls="", marker=".", color="tab:blue", label="plant"),
                       Line2D([], [], ls="", marker="D", color="tab:green", label="nominal"),
                       Line2D([], [], color="k", lw=2, label="median"),
                       Line2D([], [], color="k", lw=1, label="95 %"),
                       Line2D([], [], color="tab:green", ls=":", label="1.5x nominal"),
                       Line2D([], [], color="tab:red", ls="--", label=f"{ROBUST_LIMIT:g} s"),
                       Line2D([], [], ls="", marker="x", color="tab:red", label="missed target")],
              fontsize=7, loc="lower left", ncol=4)
    n = result.uncertainty.get("plants", "?")
    ax.set_title(title or f"launches onto {result.target} on {n} plants: l_r = {result.lr:g} m, "
                          f"T = {result.torque:g} N m", fontsize=9)
    return fig
