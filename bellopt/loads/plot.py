"""Figures of a :class:`~bellopt.loads.LoadAnalysis` (the only matplotlib user of the package)."""
from __future__ import annotations

import numpy as np

__all__ = ["plot_loads"]


def plot_loads(analysis, *, periods: int = 3):
    """Time histories of ``H`` and ``V`` over the last periods and over the launch, and
    the spectrum of the settled period with the tower's frequencies marked.

    Parameters
    ----------
    analysis : LoadAnalysis
    periods : int
        Settled periods shown (the last ones of the window).

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    a = analysis
    W = a.weight
    fig, axes = plt.subplots(3, 1, figsize=(9, 10), constrained_layout=True)
    ax = axes[0]
    w = a.window_loads
    span = periods * a.period if a.settled else min(20.0, a.window[1] - a.window[0])
    keep = w.t >= a.window[1] - span
    ax.plot(w.t[keep], w.horizontal[keep] / W, label="H / weight")
    ax.plot(w.t[keep], w.vertical[keep] / W, label="V / weight")
    ax.set_title(f"settled window (l_r = {a.lr:g} m, T = {a.torque:g} N m, {a.scheme}): "
                 f"peak |H| {a.horizontal_factor:.3g}, V {a.min_vertical / W:.3g}..."
                 f"{a.vertical_factor:.3g} x weight")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("force / weight")
    ax.legend(loc="upper right")
    ax.grid(alpha=0.3)
    ax = axes[1]
    lau = a.launch_loads
    ax.plot(lau.t, lau.horizontal / W, lw=0.6, label="H / weight")
    ax.plot(lau.t, lau.vertical / W, lw=0.6, label="V / weight")
    ax.set_title(f"launch 0..{a.launch_window[1]:.4g} s: peak |H| "
                 f"{a.launch_peak_horizontal / W:.3g}, peak V {a.launch_peak_vertical / W:.3g} x weight")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("force / weight")
    ax.legend(loc="upper right")
    ax.grid(alpha=0.3)
    ax = axes[2]
    if a.harmonics is not None:
        f = a.harmonics.frequency * np.arange(1, len(a.harmonics.horizontal) + 1)
        ax.bar(f - 0.02 * f[0] * 3, np.abs(a.harmonics.horizontal) / 1e3, width=0.1 * f[0],
               label="H")
        ax.bar(f + 0.02 * f[0] * 3, np.abs(a.harmonics.vertical) / 1e3, width=0.1 * f[0],
               label="V")
        for r in a.tower:
            ax.axvline(r.mode.frequency, color="k", ls="--", lw=1)
            ax.text(r.mode.frequency, ax.get_ylim()[1] * 0.9, f" tower {r.mode.direction[0].upper()}"
                    f" {r.mode.frequency:g} Hz", fontsize=8)
        ax.set_title(f"harmonics of one period ({a.period:.4g} s)")
        ax.legend(loc="upper right")
    else:
        ax.set_title("no harmonics: the window is not settled")
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("amplitude (kN)")
    ax.grid(alpha=0.3)
    return fig
