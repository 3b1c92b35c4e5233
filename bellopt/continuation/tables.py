"""The design-table pieces that need more than the from-rest diagrams (used by ``solve``).

* :func:`grid_coexistence`: the multistability map of a problem's grid
  (quadratic-launch diagram, resumable, plus hysteresis sweeps);
* :func:`stability_for_rows`: exact stability margins and basin stability of chosen designs;
* :func:`multi_scheme_designs`: designs where one yoke and one torque give several wanted
  schemes, each reached by its own launch from rest (validated by simulation).
"""
from __future__ import annotations

import math

from ..diagram import compute_diagram
from ..params import bell_scale
from .coexistence import coexistence_map
from .design import DesignStability, SelectingLaunch, design_stability, selecting_launch

__all__ = ["STABILITY_COLUMNS", "grid_coexistence", "multi_scheme_designs", "stability_for_rows"]

#: Columns added to a design table.
STABILITY_COLUMNS = ("stability_margin_torque", "stability_margin_lr", "coexisting_schemes",
                     "basin_stability")


def grid_coexistence(settled, *, bell, at: float, out_dir, workers=None, progress=None,
                     sweeps=None):
    """Multistability map over the grid of a settled from-rest diagram.

    Parameters
    ----------
    settled : Diagram
        Settled, constant-drive diagram.
    bell : Bell
    at : float
        Judging time of the quadratic-launch diagram, s.
    out_dir : path
        Where the quadratic diagram's chunks live (resumable).
    workers : int, optional
    progress : bool, optional
    sweeps : dict, optional
        Sweep columns of an earlier run (see :func:`~bellopt.continuation.coexistence_map`).

    Returns
    -------
    CoexistenceMap
    """

    quad = compute_diagram(settled.grid, judge="settled", at=at, launch="quadratic", bell=bell,
                           workers=workers, out_dir=out_dir, progress=progress, overwrite=True)
    return coexistence_map(settled, quadratic=quad, workers=workers or 2, sweeps=sweeps)


def stability_for_rows(bell, rows, cache, key_fn) -> list:
    """:func:`~bellopt.continuation.design.design_stability` of each ``(lr, torque, scheme)``, cached.

    Parameters
    ----------
    bell : Bell
    rows : iterable of tuple
        ``(lr, torque, scheme)``, m, N m.
    cache : object
        With ``get(key)`` and ``put(key, value)`` (JSON values).
    key_fn : callable
        ``key_fn(*parts) -> str``.

    Returns
    -------
    list of DesignStability
        One per row, as read back from the cache (the cache holds their ``to_dict()``).
    """
    import json


    # basin kicks scale with the bell: entries cached before that are not reused
    # (the reference bell's are unchanged and keep their keys)
    tag = () if bell_scale(bell).velocity == 1.0 else ("kicks scaled with the bell",)
    out = []
    for lr, T, scheme in rows:
        key = key_fn("stability", bell, lr, T, scheme, *tag)
        hit = cache.get(key)
        if hit is None:
            hit = design_stability(bell, lr=lr, torque=T, scheme=scheme).to_dict()
            hit = json.loads(json.dumps(hit, default=lambda v: None if isinstance(v, float)
                                        and not math.isfinite(v) else str(v)))
            cache.put(key, hit)
        out.append(DesignStability.from_dict(hit))
    return out


def multi_scheme_designs(cmap, bell, schemes, lr_range, torque_range, *, limit: int, cache, key_fn,
                         t_settle: float):
    """Cells of the design range where two or more wanted schemes are stable, each with
    the launch that selects it.

    Parameters
    ----------
    cmap : CoexistenceMap
    bell : Bell
    schemes : sequence of str
        The wanted schemes.
    lr_range, torque_range : Range
        The design range (``lo``, ``hi``), m and N m.
    limit : int
        Most cells examined (those with the most wanted schemes, then lowest torque).
    cache, key_fn
        As in :func:`stability_for_rows`.
    t_settle : float
        Validation run after the launch, s.

    Returns
    -------
    pandas.DataFrame
        One row per (cell, scheme): ``lr``, ``torque``, ``scheme``, ``launch``
        (``constant``, ``quadratic``, ``hold``), ``hold_torque`` (N m), ``hold_time`` (s),
        ``validated``; only cells where at least two wanted schemes got a validated launch.
    """
    import numpy as np
    import pandas as pd


    t = cmap.table
    inside = ((t["lr"] >= lr_range.lo - 1e-9) & (t["lr"] <= lr_range.hi + 1e-9)
              & (t["torque"] >= torque_range.lo - 1e-9)
              & (t["torque"] <= torque_range.hi + 1e-9))
    n_wanted = np.array([sum(x in schemes for x in str(s).split("|")) for s in t["stable_schemes"]])
    keep = inside.to_numpy() & (n_wanted >= 2)
    cells = sorted(zip(-n_wanted[keep], t["torque"].to_numpy()[keep], t["lr"].to_numpy()[keep],
                       t["stable_schemes"].to_numpy()[keep]))[:limit]
    rows = []
    for _, T, lr, stable in cells:
        lr, T = float(lr), float(T)
        got = []
        for s in [x for x in str(stable).split("|") if x in schemes]:
            key = key_fn("select", bell, lr, T, s, t_settle)
            hit = cache.get(key)
            if hit is None:
                sel = selecting_launch(bell, lr=lr, torque=T, scheme=s, t_settle=t_settle)
                cache.put(key, sel.to_dict())
            else:
                sel = SelectingLaunch.from_dict(hit)
            got.append({"lr": lr, "torque": T, "scheme": s, **sel.to_dict()})
        if sum(g["validated"] for g in got) >= 2:
            rows += got
    return pd.DataFrame(rows, columns=["lr", "torque", "scheme", "launch", "hold_torque",
                                       "hold_time", "validated"])
