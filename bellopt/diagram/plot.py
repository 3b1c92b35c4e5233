"""Figures of ringing-scheme diagrams (consumes results only; never simulates).

Colours are the paper's (docs/model.rst, 'Ringing schemes'): falling 2 black, falling 1 yellow,
flying 2 red, flying 1 green, double kiss light blue, sticking pink, no
impacts blue, other white; a cell whose run failed is grey.
"""
from __future__ import annotations

import numpy as np

from ..classify import SCHEME_NAMES
from .compute import TABLE_SCHEMES

__all__ = ["SCHEME_COLORS", "plot_diagram", "plot_difference", "plot_diagram_1d", "plot_load_map"]

#: Paper colours of the schemes (and grey for failed cells).
SCHEME_COLORS = {
    "falling_2": "#000000", "falling_1": "#ffd700", "flying_2": "#e41a1c",
    "flying_1": "#2ca02c", "double_kiss": "#87cefa", "sticking": "#ff9ecf",
    "no_impact": "#1f3fbf", "other": "#ffffff", "failed": "#9a9a9a",
}
_NAMES = dict(SCHEME_NAMES, failed="run failed (see status)")
_UNCHANGED = "#d4d4d4"


def _figure(fig, size):
    from matplotlib.figure import Figure

    if fig is None:
        return Figure(figsize=size, layout="constrained")
    fig.clear()
    return fig


def _label(axis) -> str:
    return {"lr": r"yoke offset $l_r$ [m]", "torque": r"motor torque $T$ [N m]"}.get(
        axis.name, axis.label)


def _edges(v):
    v = np.asarray(v, float)
    if len(v) == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])


def _codes(schemes):
    index = {s: k for k, s in enumerate(TABLE_SCHEMES)}
    return np.vectorize(lambda s: index.get(s, index["other"]), otypes=[int])(schemes)


def _cmap():
    from matplotlib.colors import BoundaryNorm, ListedColormap

    cmap = ListedColormap([SCHEME_COLORS[s] for s in TABLE_SCHEMES])
    return cmap, BoundaryNorm(np.arange(len(TABLE_SCHEMES) + 1) - 0.5, cmap.N)


def _legend_handles(counts=None):
    from matplotlib.patches import Patch

    out = []
    for s in TABLE_SCHEMES:
        if s == "failed" and not (counts or {}).get(s):
            continue
        label = _NAMES[s] + (f"  ({counts.get(s, 0)})" if counts is not None else "")
        out.append(Patch(facecolor=SCHEME_COLORS[s], edgecolor="black", lw=0.6, label=label))
    return out


def _mesh(ax, d, schemes, *, faded=None):
    cmap, norm = _cmap()
    g = d.grid
    ax.pcolormesh(_edges(g.x.values), _edges(g.y.values), _codes(schemes), cmap=cmap,
                  norm=norm, shading="flat", rasterized=True)
    if faded is not None:  # unchanged cells: one light grey, so white (other) still shows
        from matplotlib.colors import ListedColormap

        over = np.ma.masked_where(~faded, np.ones(faded.shape))
        ax.pcolormesh(_edges(g.x.values), _edges(g.y.values), over,
                      cmap=ListedColormap([_UNCHANGED]), shading="flat", rasterized=True)
    ax.set_xlabel(_label(g.x))
    ax.set_ylabel(_label(g.y))
    for side in ax.spines.values():
        side.set_linewidth(0.8)


def _describe(d) -> str:
    sched = d.launch.split("(")[0]
    sched = {"Constant": "constant drive", "QuadraticLaunch": "quadratic launch"}.get(sched, sched)
    if d.judge == "settled":
        when = f"settled after {(d.at - d.window) / 60:g} min (judged on the last {d.window:g} s)"
    elif d.judge == "perceived":
        when = f"perceived after {d.at / 60:g} min (last {d.window:g} s)"
    else:
        when = "judged ?"
    return f"{when}, {sched}"


def plot_diagram(diagram, *, fig=None, title=None):
    """The scheme of every cell in the paper's colours, with a legend of counts.

    Parameters
    ----------
    diagram : Diagram
    fig : matplotlib.figure.Figure, optional
        Drawn on (cleared); default a new 10 x 6 in figure.
    title : str, optional
        Default: judge, time and launch.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = _figure(fig, (10, 6))
    ax = fig.subplots()
    _mesh(ax, diagram, diagram.schemes())
    counts = diagram.counts()
    ax.set_title(title or f"Ringing schemes of {len(diagram)} cells, each from rest\n"
                          f"{_describe(diagram)}")
    fig.legend(handles=_legend_handles(counts), loc="outside right center", frameon=False,
               fontsize="small", title="scheme (cells)", title_fontsize="small")
    return fig


def plot_difference(diff, *, fig=None, label_a=None, label_b=None):
    """Two diagrams side by side and a third panel of the cells that changed.

    The third panel shows each changed cell in the colour of its scheme in B;
    cells with the same scheme in both are light grey.

    Parameters
    ----------
    diff : DiagramDifference
    fig : matplotlib.figure.Figure, optional
    label_a, label_b : str, optional
        Titles of the two diagrams (default: judge, time and launch).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = _figure(fig, (17, 5.6))
    axs = fig.subplots(1, 3, sharex=True, sharey=True)
    a, b = diff.a, diff.b
    _mesh(axs[0], a, a.schemes())
    _mesh(axs[1], b, b.schemes())
    changed = diff.table["changed"].to_numpy().reshape(a.grid.shape)
    _mesh(axs[2], b, b.schemes(), faded=~changed)
    axs[0].set_title("A: " + (label_a or _describe(a)), fontsize="medium")
    axs[1].set_title("B: " + (label_b or _describe(b)), fontsize="medium")
    n = len(diff.table)
    axs[2].set_title(f"cells that changed, in B's colour: {diff.n_changed} of {n} "
                     f"({100 * diff.n_changed / n:.1f} %)", fontsize="medium")
    from matplotlib.patches import Patch

    handles = _legend_handles() + [Patch(facecolor=_UNCHANGED, edgecolor="black", lw=0.6,
                                         label="unchanged (right panel)")]
    fig.legend(handles=handles, loc="outside lower center", ncols=5, frameon=False,
               fontsize="small")
    return fig


_IND = (("w2_at_phi2_zero", r"$|\omega_2|$ at $\varphi_2 = 0$ [rad/s]"),
        ("w2_after_impact", r"$\omega_2$ after impact [rad/s]"),
        ("energy_dissipated", r"$E_d$ at impact [J]"))


def plot_diagram_1d(diagram, *, fig=None, title=None):
    """The one-parameter diagram: a strip of schemes and the three indicators.

    Each cell's indicator values over its analysis window are drawn as dots at
    its parameter value; the scheme ranges are the coloured strip on top and
    the light bands behind the dots.

    Parameters
    ----------
    diagram : Diagram1D
    fig : matplotlib.figure.Figure, optional
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = _figure(fig, (11, 9))
    axs = fig.subplots(4, 1, sharex=True, height_ratios=[0.35, 1, 1, 1])
    g = diagram.grid
    x = g.x.values
    xe = _edges(x)
    cmap, norm = _cmap()
    codes = _codes(diagram.table["scheme"].to_numpy(dtype=object))
    axs[0].pcolormesh(xe, [0, 1], codes[None, :], cmap=cmap, norm=norm, shading="flat")
    axs[0].set_yticks([])
    axs[0].set_ylabel("scheme", rotation=0, ha="right", va="center")
    ind = diagram.indicators
    for ax, (name, label) in zip(axs[1:], _IND):
        for k, s in enumerate(diagram.table["scheme"]):
            if s not in ("other",):
                ax.axvspan(xe[k], xe[k + 1], color=SCHEME_COLORS[s], alpha=0.16, lw=0)
        sel = ind[ind["indicator"] == name]
        ax.scatter(sel[g.x.name], sel["value"], s=1.5, color="0.1", lw=0, rasterized=True)
        ax.set_ylabel(label)
        ax.grid(True, color="0.88", lw=0.5)
        ax.set_axisbelow(True)
    axs[-1].set_xlabel(_label(g.x))
    axs[-1].set_xlim(xe[0], xe[-1])
    fixed = (f"$T$ = {g.torque:g} N m" if g.x.name != "torque" else f"$l_r$ = {g.lr:g} m")
    fig.suptitle(title or f"One-parameter diagram, {fixed}, each cell from rest; "
                          f"{_describe(diagram)}")
    counts = {s: int((diagram.table["scheme"] == s).sum()) for s in TABLE_SCHEMES}
    fig.legend(handles=_legend_handles(counts), loc="outside lower center", ncols=5,
               frameon=False, fontsize="small")
    return fig


def _boundaries(ax, d, schemes):
    """Lines between cells of different schemes (drawn over another map)."""
    g = d.grid
    xe, ye = _edges(g.x.values), _edges(g.y.values)
    codes = _codes(schemes)
    segs = []
    for j in range(codes.shape[0]):           # vertical edges (between x neighbours)
        for i in np.flatnonzero(codes[j, 1:] != codes[j, :-1]):
            segs.append([(xe[i + 1], ye[j]), (xe[i + 1], ye[j + 1])])
    for j in np.arange(codes.shape[0] - 1):   # horizontal edges (between y neighbours)
        for i in np.flatnonzero(codes[j + 1] != codes[j]):
            segs.append([(xe[i], ye[j + 1]), (xe[i + 1], ye[j + 1])])
    from matplotlib.collections import LineCollection

    ax.add_collection(LineCollection(segs, colors="black", linewidths=0.6))


def plot_load_map(diagram, *, fig=None, title=None):
    """The scheme map beside the maps of the horizontal and vertical load factors
    (peak ``|H|`` and peak ``V`` over the weight), scheme boundaries drawn over them.

    Parameters
    ----------
    diagram : Diagram
        Computed with ``loads=True`` (columns ``horizontal_factor``, ``vertical_factor``).
    fig : matplotlib.figure.Figure, optional
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    t = diagram.table
    if "horizontal_factor" not in t.columns:
        raise ValueError("the diagram has no loads (compute it with loads=True)")
    fig = _figure(fig, (18, 5.8))
    axs = fig.subplots(1, 3, sharex=True, sharey=True)
    schemes = diagram.schemes()
    _mesh(axs[0], diagram, schemes)
    axs[0].set_title("ringing scheme", fontsize="medium")
    g = diagram.grid
    for ax, col, name, cmap in ((axs[1], "horizontal_factor", "peak |H| / weight", "viridis"),
                                (axs[2], "vertical_factor", "peak V / weight", "magma")):
        v = t[col].to_numpy(float).reshape(g.shape)
        m = ax.pcolormesh(_edges(g.x.values), _edges(g.y.values), np.ma.masked_invalid(v),
                          cmap=cmap, shading="flat", rasterized=True)
        _boundaries(ax, diagram, schemes)
        fig.colorbar(m, ax=ax, label=name)
        ax.set_title(f"{name} over the judged window (lines: scheme boundaries)",
                     fontsize="medium")
        ax.set_xlabel(_label(g.x))
    fig.suptitle(title or f"Loads on the bearings, {len(diagram)} cells: {_describe(diagram)}")
    fig.legend(handles=_legend_handles(diagram.counts()), loc="outside lower center", ncols=5,
               frameon=False, fontsize="small")
    return fig
