"""Figure of a continued branch (consumes a result; computes nothing)."""
from __future__ import annotations

import math

import numpy as np

__all__ = ["plot_branch"]

_MARKERS = {"fold": ("s", "tab:red"), "branch_point": ("D", "tab:red"),
            "period_doubling": ("^", "tab:purple"), "torus": ("o", "tab:purple"),
            "grazing": ("v", "tab:orange"), "sequence_change": ("P", "tab:green"),
            "stop": ("x", "k"), "end": ("|", "0.4")}
_UNITS = {"torque": "T (N m)", "lr": "l_r (m)"}


def plot_branch(result, *, title: str | None = None):
    """Bell and clapper amplitude against the parameter: stable solid, unstable dashed,
    special points marked.

    Parameters
    ----------
    result : ContinuationResult
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 5.5), layout="constrained")
    axes = [fig.add_subplot(2, 1, 1), fig.add_subplot(2, 1, 2)]
    x = np.array([p.value for p in result.points])
    stable = np.array([p.stable for p in result.points])
    for ax, attr, label in ((axes[0], "bell_amplitude", "bell amplitude (deg)"),
                            (axes[1], "clapper_amplitude", "clapper amplitude (deg)")):
        y = np.degrees([getattr(p, attr) for p in result.points])
        # one line piece per run of equal stability; neighbours share their end point
        start = 0
        for i in range(1, len(x) + 1):
            if i == len(x) or stable[i] != stable[start]:
                j = min(i + 1, len(x))
                ax.plot(x[start:j], y[start:j], "-" if stable[start] else "--", color="tab:blue",
                        lw=1.6, label=("stable" if stable[start] else "unstable"))
                start = i
        seen = set()
        for s in result.special:
            mk, col = _MARKERS.get(s.kind, ("*", "k"))
            if 0 <= s.index < len(result.points):
                lab = s.kind if s.kind not in seen else None
                seen.add(s.kind)
                ax.plot([s.value], [math.degrees(getattr(result.points[s.index], attr))], mk,
                        color=col, ms=8, label=lab, ls="none")
        ax.set_ylabel(label)
        handles, labels = ax.get_legend_handles_labels()
        uniq = dict(zip(labels, handles))
        ax.legend(uniq.values(), uniq.keys(), fontsize=8, loc="best")
        ax.grid(alpha=0.3)
    axes[1].set_xlabel(_UNITS.get(result.param, result.param))
    axes[0].set_title(title or f"{result.scheme} orbit continued in {result.param} "
                               f"({result.status}: {result.message})", fontsize=9)
    return fig
