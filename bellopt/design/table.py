"""Design tables: candidate designs, robustness margins, sorting by objective.

Pure analysis on tables (pandas); no simulation and no plotting here.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._io import write_csv

__all__ = ["DesignTable", "robustness_margins", "DESIGN_COLUMNS", "LAUNCH_COLUMNS",
           "RANKING_COLUMNS"]

#: Columns of a design table, in order (units: docs/guide/outputs.rst).
DESIGN_COLUMNS = ("lr", "torque", "scheme", "scheme_2min", "scheme_settled",
                  "robustness_margin_lr", "robustness_margin_torque", "margin_is_lower_bound",
                  "stability_margin_torque",
                  "stability_margin_lr", "stability_margin_is_lower_bound",
                  "coexisting_schemes", "basin_stability",
                  "transient_constant",
                  "transient_quadratic", "transient_optimised", "max_energy_dissipated",
                  "peak_motor_torque", "recommended_launch", "transient_worst", "transient_p95",
                  "on_target_2min_share")
#: Every launch kind's nominal and worst transient (s), the plants without a stable target
#: orbit, the scheme each launch lands on (nominal bell), why the launch is recommended,
#: and the design ranking.
LAUNCH_COLUMNS = ("transient_energy_pumping", "transient_robust_open_loop",
                  "transient_zone_switch", "transient_switch_closed_loop", "transient_closed_loop",
                  "worst_constant", "worst_quadratic", "worst_energy_pumping", "worst_optimised",
                  "worst_robust_open_loop", "worst_zone_switch", "worst_switch_closed_loop",
                  "worst_closed_loop",
                  "plants_without_target_orbit", "launch_schemes", "recommended_why")
RANKING_COLUMNS = ("meets_limits", "pareto", "design_score", "recommended_design")
DESIGN_COLUMNS = DESIGN_COLUMNS + LAUNCH_COLUMNS + RANKING_COLUMNS


def robustness_margins(cells, lr0: float, torque0: float, scheme: str, *,
                       column="scheme_settled"):
    """Distance from a design to the nearest grid cell of another scheme.

    Along the ``lr`` axis at the design's torque, and along ``torque`` at its ``lr``.

    Parameters
    ----------
    cells : pandas.DataFrame
        Diagram cells with columns ``lr`` (m), ``torque`` (N m) and ``column``.
    lr0, torque0 : float
        The design, m and N m; must be a cell of the grid.
    scheme : str
        The design's scheme.

    Returns
    -------
    margin_lr, margin_torque : float
        m and N m: the distance to the nearest cell of another scheme along
        the axis or, if a grid edge is nearer, the distance to that edge (a
        lower bound: beyond the edge the scheme is not known).
    lower_bound : bool
        True if either margin is such a lower bound.
    """
    out = []
    lower = False
    for axis, other, v0 in (("lr", "torque", lr0), ("torque", "lr", torque0)):
        fixed = torque0 if axis == "lr" else lr0
        line = cells[np.isclose(cells[other], fixed, rtol=0, atol=1e-9)]
        vals = line[axis].to_numpy()
        diff = line[line[column] != scheme][axis].to_numpy()
        d_other = float(np.min(np.abs(diff - v0))) if len(diff) else np.inf
        # Beyond the grid's edges the scheme is unknown: an edge nearer than
        # any other scheme only bounds the margin from below.
        d_edge = float(min(vals.max() - v0, v0 - vals.min())) if len(vals) else 0.0
        if d_edge < d_other:
            lower = True
            out.append(d_edge)
        else:
            out.append(d_other)
    return out[0], out[1], lower


@dataclass(frozen=True)
class DesignTable:
    """Candidate designs, one row each, sorted by the problem's objective.

    Attributes
    ----------
    frame : pandas.DataFrame
        Columns :data:`DESIGN_COLUMNS`: ``lr`` m, ``torque`` N m, schemes, the grid-based
        from-rest margins ``robustness_margin_*`` (m, N m: distance to the nearest cell
        whose run from rest ends elsewhere), the exact ``stability_margin_*`` (N m, m:
        distance to where the scheme's orbit loses stability or stops existing, by
        continuation; ``stability_margin_is_lower_bound``: the continuation reached its
        range on the nearer side without a boundary), ``coexisting_schemes``
        (``|``-joined stable schemes of the cell), ``basin_stability`` (share of
        sampled disturbances that return), transient times of the constant, quadratic and optimised
        launches (s; NaN where not computed or not reached), largest energy
        dissipated at one impact (J), peak motor amplitude of the recommended launch (N m),
        the recommended launch (:func:`bellopt.design.recommend.recommend_launch`) and,
        over the sampled plants of the problem's uncertainty set, its worst and
        95th-percentile transient (s; inf when a plant misses the target) and its share
        on the target after 2 minutes; then :data:`LAUNCH_COLUMNS` (``transient_<kind>``
        nominal and ``worst_<kind>`` over the plants that have the target orbit, s) and
        :data:`RANKING_COLUMNS` (:func:`bellopt.design.recommend.rank_designs`).
    objective : str
    """

    frame: object
    objective: str

    def to_pandas(self):
        """The table (a copy)."""
        return self.frame.copy()

    def to_csv(self, path) -> None:
        """Write the table as CSV (``design_table.csv``).

        Parameters
        ----------
        path : str or path-like
            The file to write (overwritten, atomically; units in ``NAME.units.json``).
        """
        write_csv(path, self.frame)

    def to_markdown(self) -> str:
        """A GitHub-flavoured Markdown table (no extra dependency)."""
        cols = list(self.frame.columns)
        lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
        for _, row in self.frame.iterrows():
            cells = []
            for c in cols:
                v = row[c]
                if isinstance(v, (float, np.floating)):
                    cells.append("" if np.isnan(v) else f"{v:.4g}")
                else:
                    cells.append(str(v))
            lines.append("| " + " | ".join(cells) + " |")
        return "\n".join(lines) + "\n"

    def __len__(self):
        return len(self.frame)
