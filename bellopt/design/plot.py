"""Figures of a design ranking (consumes :func:`bellopt.design.recommend.rank_designs` output)."""
from __future__ import annotations

import math

__all__ = ["plot_pareto"]


def plot_pareto(frame, *, title: str = ""):
    """The judged candidates: recommended launch's worst transient against the stability margin.

    Parameters
    ----------
    frame : pandas.DataFrame
        Rows of a design table with ``transient_worst`` (s), ``stability_margin_torque``
        (N m), ``basin_stability``, ``pareto``, ``recommended_design``, ``lr`` (m)
        and ``torque`` (N m).
    title : str

    Returns
    -------
    matplotlib.figure.Figure
        Front members filled, others hollow; the recommended design starred;
        colour: basin stability.
    """
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.4), constrained_layout=True)
    f = frame[frame["transient_worst"].notna()]
    x = f["stability_margin_torque"].astype(float)
    y = f["transient_worst"].astype(float).where(lambda v: v.map(math.isfinite))
    c = f["basin_stability"].astype(float)
    front = f["pareto"].astype(bool)
    sc = ax.scatter(x[front], y[front], c=c[front], cmap="viridis", vmin=0, vmax=1, s=60,
                    edgecolors="k", label="Pareto front")
    ax.scatter(x[~front], y[~front], facecolors="none", edgecolors="grey", s=60,
               label="dominated / outside limits")
    rec = f["recommended_design"].astype(bool)
    ax.scatter(x[rec], y[rec], marker="*", s=320, facecolors="none", edgecolors="magenta",
               linewidths=1.8, label="recommended")
    for xi, yi, lr, T in zip(x, y, f["lr"], f["torque"]):
        if math.isfinite(xi) and math.isfinite(yi):
            ax.annotate(f"({lr:g}, {T:g})", (xi, yi), textcoords="offset points",
                        xytext=(5, 4), fontsize=7)
    fig.colorbar(sc, ax=ax, label="basin stability")
    ax.set_xlabel("stability margin in T, N m")
    ax.set_ylabel("recommended launch: worst transient, s")
    ax.set_title(title or "candidate designs")
    ax.legend(fontsize=8, loc="best")
    return fig
