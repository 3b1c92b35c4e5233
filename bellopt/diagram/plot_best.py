"""Figures of a best-launch diagram (consumes results only; never simulates)."""
from __future__ import annotations

import numpy as np

from ..classify import SCHEME_NAMES
from .plot import SCHEME_COLORS, _edges, _figure, _label

__all__ = ["plot_launch_comparison"]

_LAUNCH_COLORS = {"constant": "#bdbdbd", "quadratic": "#6baed6", "best": "#08306b"}


def _bars(ax, comparison):
    rows = comparison[comparison["scheme"] != "total"]
    x = np.arange(len(rows))
    w = 0.26
    for k, name in enumerate(("constant", "quadratic", "best")):
        ax.bar(x + (k - 1) * w, rows[name], w, color=_LAUNCH_COLORS[name],
               label={"best": "bellopt's best launch"}.get(name, name))
    ax.scatter(x, rows["settled"], marker="_", s=900, color="black", zorder=3,
               label="settled (38 min) cells")
    ax.set_xticks(x, [SCHEME_NAMES.get(s, s) for s in rows["scheme"]], rotation=20,
                  ha="right", fontsize="small")
    ax.set_ylabel("cells on their settled scheme at 2 min")
    ax.legend(fontsize="small", frameon=False)
    tot = comparison[comparison["scheme"] == "total"].iloc[0]
    ax.set_title(f"proper settled cells on their scheme at 2 min: constant "
                 f"{100 * tot.constant / tot.settled:.1f} %, quadratic "
                 f"{100 * tot.quadratic / tot.settled:.1f} %, best "
                 f"{100 * tot.best / tot.settled:.1f} % (of {int(tot.settled)})",
                 fontsize="medium")


def _kinds(ax, diagram):
    from matplotlib.colors import ListedColormap

    t = diagram.table
    g = diagram.grid
    kinds = ["constant", "landing", "pumping", "quadratic", "missed", "no target"]
    colors = ["#f0f0f0", "#08306b", "#4292c6", "#9ecae1", SCHEME_COLORS["falling_1"], "#ffffff"]
    lab = np.where(t["launch_status"] == "missed", "missed",
                   np.where(t["launch_status"] != "ok", "no target", t["launch_kind"]))
    code = np.array([kinds.index(k) if k in kinds else len(kinds) - 1 for k in lab])
    ax.pcolormesh(_edges(g.x.values), _edges(g.y.values), code.reshape(g.shape),
                  cmap=ListedColormap(colors), vmin=-0.5, vmax=len(kinds) - 0.5,
                  shading="flat", rasterized=True, edgecolors="none")
    ax.set_xlabel(_label(g.x))
    ax.set_ylabel(_label(g.y))
    from matplotlib.patches import Patch

    counts = {k: int((lab == k).sum()) for k in kinds}
    ax.legend(handles=[Patch(facecolor=c, edgecolor="black", lw=0.6, label=f"{k} ({counts[k]})")
                       for k, c in zip(kinds, colors)], fontsize="small", loc="upper left",
              frameon=True, framealpha=0.9)
    ax.set_title("launch chosen per cell (missed: no launch within A_max reached the target)",
                 fontsize="medium")


def plot_launch_comparison(diagram, comparison, *, fig=None):
    """Bars per proper settled scheme (cells on it at 2 min with constant drive, the
    quadratic launch and the best launch) and the map of the launch chosen per cell.

    Parameters
    ----------
    diagram : BestLaunchDiagram or Diagram
        A best-launch diagram (its table with the ``launch_*`` columns), e.g.
        read back with :func:`~bellopt.diagram.read_diagram`.
    comparison : pandas.DataFrame
        :func:`~bellopt.diagram_best.launch_comparison` of ``diagram``.
    fig : matplotlib.figure.Figure, optional
        Drawn on (cleared); default a new 15 x 5.5 in figure.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = _figure(fig, (15, 5.5))
    a, b = fig.subplots(1, 2, width_ratios=(1, 1.2))
    _bars(a, comparison)
    _kinds(b, diagram)
    return fig
