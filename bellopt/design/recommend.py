"""Which launch to recommend, and which design: the rules, in one place.

:func:`recommend_launch` ranks the launch kinds a drive can run by their
figures over the sampled plants of the problem's uncertainty set
(:data:`LAUNCH_RULE` says how); :func:`rank_designs` judges candidate designs
on everything they measure and recommends one (:data:`DESIGN_RULE`). Both are
pure functions of result tables: no simulation here.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["SENSORS", "DEFAULT_SENSOR", "LAUNCH_KINDS", "ELIGIBLE", "LAUNCH_RULE",
           "LaunchRecommendation", "recommend_launch", "CRITERIA", "LIMIT_KEYS", "DESIGN_RULE",
           "DesignRanking", "rank_designs", "LimitsError"]

#: What a drive can sense (``[motor] sensor``).
SENSORS = ("none", "zone-switch", "encoder", "encoder+microphone")
#: The default: a time table runs on every drive, so a recommendation made for a drive
#: without sensors holds for any drive.
DEFAULT_SENSOR = "none"
#: Every launch kind, in the order tables list them.
LAUNCH_KINDS = ("constant", "quadratic", "energy_pumping", "optimised", "robust_open_loop",
                "zone_switch", "switch_closed_loop", "closed_loop")
_OPEN_LOOP = LAUNCH_KINDS[:5]
#: The launch kinds a drive with each sensor can run (an encoder also sees the zone
#: crossings, so it can run the zone-switch launches).
ELIGIBLE = {"none": _OPEN_LOOP, "zone-switch": _OPEN_LOOP + ("zone_switch", "switch_closed_loop"),
            "encoder": LAUNCH_KINDS, "encoder+microphone": LAUNCH_KINDS}

#: The launch rule, as written in the docs and in ``summary.json``.
LAUNCH_RULE = (
    "Among the launch kinds the drive's sensor can run and that were replayed on the sampled "
    "plants: launches that miss the target on the nominal plant or on a plant where the target "
    "has a stable orbit rank last (fewer such plants first); then the smallest worst "
    "transient over the plants where the target has a stable orbit, then the smallest 95th "
    "percentile, then the smallest nominal transient. Launch kinds not replayed on the plants "
    "rank after all replayed ones, by their nominal transient.")


def _num(v) -> float:
    """A transient from a result file: None (JSON's inf) is infinite, missing is NaN."""
    if v is None:
        return math.inf
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def _figures(name: str, s: dict) -> dict:
    """Worst, p95, nominal and misses of one launch on the basis the rule uses."""
    nominal = _num(s.get("nominal", s.get("transient_time", math.nan)))
    n_exists = s.get("n_target_exists")
    checked = n_exists is not None and int(n_exists) >= 0 and "worst_target_exists" in s
    worst = _num(s.get("worst_target_exists") if checked else s.get("worst", math.nan))
    p95 = _num(s.get("p95_target_exists") if checked else s.get("p95", math.nan))
    if checked and math.isnan(worst):  # the existence figures were not filled in
        worst, p95 = _num(s.get("worst", math.nan)), _num(s.get("p95", math.nan))
    # replayed on at least one plant of the set (an empty set gives no worst case)
    evaluated = "worst" in s and "n_missed" in s and int(s.get("n_plants", 1) or 0) > 0
    misses = 0
    if evaluated:
        misses = int(s.get("n_missed") or 0) - int(s.get("n_no_target_orbit") or 0)
    if not math.isfinite(nominal):
        misses += 1
    return {"launch": name, "evaluated": evaluated, "misses": misses, "worst": worst,
            "p95": p95, "nominal": nominal,
            "n_no_target_orbit": int(s.get("n_no_target_orbit") or 0)}


def _key(f: dict):
    big = math.inf
    clean = [v if not math.isnan(v) else big for v in (f["worst"], f["p95"], f["nominal"])]
    if not f["evaluated"]:
        return (1, 0, 0, big, big, clean[2])
    return (0, f["misses"] > 0, f["misses"], *clean)


@dataclass(frozen=True)
class LaunchRecommendation:
    """What :func:`recommend_launch` returns.

    Attributes
    ----------
    status : str
        ``"ok"``; ``"none_eligible"`` when no launch the sensor allows has figures.
    message : str
    launch : str or None
        The recommended launch kind.
    sensor : str
    reason : str
        Why, in one sentence with its figures (s).
    ranking : tuple of dict
        Every eligible launch with figures, best first: ``launch, rank, evaluated,
        misses`` (plants with the target orbit missed, the nominal one included),
        ``worst, p95, nominal`` (s; inf: missed) and ``n_no_target_orbit``.
    ineligible : tuple of str
        Launch kinds with figures that the sensor cannot run.
    rule : str
        :data:`LAUNCH_RULE`.
    """

    status: str
    message: str
    launch: str | None
    sensor: str
    reason: str
    ranking: tuple
    ineligible: tuple
    rule: str = LAUNCH_RULE

    def to_dict(self) -> dict:
        """The recommendation as plain Python objects.

        Returns
        -------
        dict
            The fields (inf stays inf; the JSON writers make it null).
        """
        return {"status": self.status, "message": self.message, "launch": self.launch,
                "sensor": self.sensor, "reason": self.reason,
                "ranking": [dict(r) for r in self.ranking], "ineligible": list(self.ineligible),
                "rule": self.rule}

    def to_pandas(self):
        """The ranking as a table.

        Returns
        -------
        pandas.DataFrame
            One row per eligible launch, best first.
        """
        import pandas as pd

        return pd.DataFrame([dict(r) for r in self.ranking])


def _s(v: float) -> str:
    return "missed" if v == math.inf else ("-" if math.isnan(v) else f"{v:.4g} s")


def recommend_launch(launches, *, sensor: str = DEFAULT_SENSOR) -> LaunchRecommendation:
    """The best launch for a drive with ``sensor``, by :data:`LAUNCH_RULE`.

    Parameters
    ----------
    launches : mapping of str to dict
        Launch kind -> its figures: a :class:`~bellopt.robust.evaluate.LaunchRobustness`
        dict (``nominal, p95, worst, n_missed``, optionally ``n_no_target_orbit``,
        ``n_target_exists``, ``p95_target_exists``, ``worst_target_exists``; s, None or
        inf for missed) or, for a launch not replayed on the plants, just ``nominal``
        (or ``transient_time``), s.
    sensor : str
        One of :data:`SENSORS`.

    Returns
    -------
    LaunchRecommendation

    Raises
    ------
    ValueError
        For a sensor not in :data:`SENSORS`.
    """
    if sensor not in SENSORS:
        raise ValueError(f"unknown sensor {sensor!r}; one of {', '.join(SENSORS)}")
    allowed = ELIGIBLE[sensor]
    figs = [_figures(name, dict(s)) for name, s in launches.items() if name in allowed]
    ineligible = tuple(name for name in launches if name not in allowed)
    figs.sort(key=_key)
    ranking = tuple(dict(f, rank=i + 1) for i, f in enumerate(figs))
    if not ranking:
        return LaunchRecommendation("none_eligible", f"no launch a drive with sensor {sensor!r} "
                                    "can run has figures", None, sensor, "", (), ineligible)
    best = ranking[0]
    if not best["evaluated"]:
        reason = (f"fastest on the nominal bell ({_s(best['nominal'])}); not replayed on the "
                  "sampled plants")
    elif best["misses"]:
        reason = (f"every launch misses the target on some plant; {best['launch']} misses "
                  f"{best['misses']}, the fewest")
    else:
        others = [r for r in ranking[1:] if r["evaluated"]]
        nxt = others[0] if others else None
        reason = (f"smallest worst transient over the plants ({_s(best['worst'])}; p95 "
                  f"{_s(best['p95'])}, nominal {_s(best['nominal'])})")
        if nxt is not None:
            if nxt["misses"]:
                reason += f"; next {nxt['launch']} misses {nxt['misses']} plant(s)"
            else:
                reason += f"; next {nxt['launch']}: worst {_s(nxt['worst'])}"
        if best["n_no_target_orbit"]:
            reason += (f"; {best['n_no_target_orbit']} plant(s) without a stable target orbit "
                       "left out")
    return LaunchRecommendation("ok", f"{best['launch']} for sensor {sensor!r}", best["launch"],
                                sensor, reason, ranking, ineligible)


# -- designs ---------------------------------------------------------------
#: Design criteria: name -> (design-table column, sense: +1 larger is better, -1 smaller, unit).
CRITERIA = {
    "launch_worst": ("transient_worst", -1, "s"),
    "stability_margin_torque": ("stability_margin_torque", +1, "N m"),
    "stability_margin_lr": ("stability_margin_lr", +1, "m"),
    "basin_stability": ("basin_stability", +1, ""),
    "peak_motor_torque": ("peak_motor_torque", -1, "N m"),
    "peak_horizontal_kN": ("peak_horizontal_kN", -1, "kN"),
    "horizontal_factor": ("horizontal_factor", -1, ""),
}
#: The limits a problem may set (``[objective]``): key -> (criterion, "max" or "min").
LIMIT_KEYS = {f"{'max' if sense < 0 else 'min'}_{name}": (name, "max" if sense < 0 else "min")
              for name, (_, sense, _u) in CRITERIA.items()}

#: The design rule, as written in the docs and in ``summary.json``.
DESIGN_RULE = (
    "Each candidate design whose launches were replayed on the plants is judged on the "
    "criteria it has figures for: the recommended launch's worst transient, the stability "
    "margins in T and l_r and the basin stability (continuation), the peak motor torque and, "
    "when the loads were computed, the peak horizontal force and the horizontal factor. "
    "Candidates outside a limit of the problem are dropped. Of the others, the Pareto front "
    "(no other candidate at least as good on every criterion and better on one) is kept. "
    "With maximise = \"robustness\" or with [objective.weights], each criterion is scaled "
    "over the front to 0 (worst) .. 1 (best) and weighted (default 1 each) and the front's "
    "largest weighted sum is recommended (ties: the objective's order); otherwise the first "
    "candidate of the front in the objective's order (minimise launch_time: the recommended "
    "launch's worst transient, then its nominal one).")


class LimitsError(ValueError):
    """No candidate meets the problem's limits; ``closest`` names the nearest one."""

    def __init__(self, message: str, closest: dict | None = None):
        super().__init__(message)
        self.closest = closest


@dataclass(frozen=True)
class DesignRanking:
    """What :func:`rank_designs` returns.

    Attributes
    ----------
    status : str
        ``"ok"``; ``"not_ranked"`` when no candidate has launch figures over the plants.
    message : str
    frame : pandas.DataFrame
        The judged candidates (the input rows that have launch figures), with
        ``meets_limits`` (bool), ``pareto`` (bool), ``design_score`` (NaN off the
        front or outside the limits) and ``recommended_design`` (bool).
    recommended : int or None
        Index (in the input frame) of the recommended design.
    criteria : tuple of str
        The criteria used (names of :data:`CRITERIA`).
    weights, limits : dict
    rule : str
    """

    status: str
    message: str
    frame: object
    recommended: object
    criteria: tuple
    weights: dict
    limits: dict
    rule: str = DESIGN_RULE

    def to_dict(self) -> dict:
        """Status, rule, criteria, weights, limits and the judged rows.

        Returns
        -------
        dict
        """
        return {"status": self.status, "message": self.message, "rule": self.rule,
                "criteria": {c: {"column": CRITERIA[c][0],
                                 "better": "larger" if CRITERIA[c][1] > 0 else "smaller",
                                 "unit": CRITERIA[c][2]} for c in self.criteria},
                "weights": dict(self.weights), "limits": dict(self.limits),
                "recommended": None if self.recommended is None else int(self.recommended),
                "candidates": self.to_pandas().to_dict("records")}

    def to_pandas(self):
        """The judged candidates (a copy).

        Returns
        -------
        pandas.DataFrame
        """
        return self.frame.copy()


def _violation(row, limits) -> float:
    """Sum of the relative amounts by which a row misses its limits (0: meets them all)."""
    total = 0.0
    for key, bound in limits.items():
        name, kind = LIMIT_KEYS[key]
        v = float(row[CRITERIA[name][0]])
        if math.isnan(v):
            total += 1.0
            continue
        gap = (v - bound) if kind == "max" else (bound - v)
        if gap > 0:
            total += gap / max(abs(bound), 1e-12) if math.isfinite(gap) else 1e6
    return total


def _limits_error(judged, viol, limits) -> LimitsError:
    """The error when no judged candidate meets ``limits``: names the closest one."""
    r = judged.loc[viol.idxmin()]
    closest = {"lr": float(r["lr"]), "torque": float(r["torque"]),
               **{k: float(r[CRITERIA[LIMIT_KEYS[k][0]][0]]) for k in limits}}
    lims = ", ".join(f"{k} = {v:g}" for k, v in limits.items())
    got = ", ".join(f"{CRITERIA[LIMIT_KEYS[k][0]][0]} = {closest[k]:.4g}" for k in limits)
    return LimitsError(f"no candidate meets the limits {lims}; closest: l_r = "
                       f"{closest['lr']:g} m, T = {closest['torque']:g} N m ({got})", closest)


def _pareto_front(M):
    """Rows of ``M`` (n, criteria; larger is better) that no other row dominates, shape (n,)."""
    import numpy as np

    front = np.ones(len(M), bool)
    for i in range(len(M)):
        dominated = np.all(M >= M[i], axis=1) & np.any(M > M[i], axis=1)
        front[i] = not dominated.any()
    return front


def _front_scores(F, crit, weights):
    """Weighted sum of each front row's criteria, each scaled to 0..1 over the front."""
    import numpy as np

    score = np.zeros(len(F))
    for j, c in enumerate(crit):
        col = F[:, j]
        finite = col[np.isfinite(col)]
        lo, hi = (finite.min(), finite.max()) if len(finite) else (0.0, 0.0)
        scaled = np.where(np.isfinite(col), (col - lo) / (hi - lo) if hi > lo else 1.0, 0.0)
        score += float(weights.get(c, 1.0)) * scaled
    return score


def rank_designs(frame, *, weights=None, limits=None, scored: bool = True) -> DesignRanking:
    """Judge candidate designs by :data:`DESIGN_RULE`.

    Parameters
    ----------
    frame : pandas.DataFrame
        Design-table rows in the objective's order (columns of :data:`CRITERIA` that
        exist are used; ``transient_worst`` NaN means not replayed: such rows are not
        judged).
    weights : dict, optional
        Criterion name -> weight >= 0 (default 1 each).
    limits : dict, optional
        Key of :data:`LIMIT_KEYS` -> bound in the criterion's unit.
    scored : bool
        Recommend the front's largest weighted score; False: the front's first row.

    Returns
    -------
    DesignRanking

    Raises
    ------
    LimitsError
        When no judged candidate meets the limits; names the limits and the closest
        candidate (the smallest summed relative violation).
    """
    import numpy as np

    weights = dict(weights or {})
    limits = dict(limits or {})
    judged = frame[frame["transient_worst"].notna()].copy() if "transient_worst" in frame \
        else frame.iloc[0:0].copy()
    for col in ("meets_limits", "pareto", "recommended_design"):
        judged[col] = False
    judged["design_score"] = math.nan
    if not len(judged):
        return DesignRanking("not_ranked", "no candidate was replayed on the plants", judged,
                             None, (), weights, limits)
    crit = tuple(c for c, (col, _s2, _u) in CRITERIA.items()
                 if col in judged and judged[col].notna().any())
    viol = judged.apply(lambda r: _violation(r, limits), axis=1)
    judged["meets_limits"] = viol <= 0
    if not judged["meets_limits"].any():
        raise _limits_error(judged, viol, limits)
    ok = judged[judged["meets_limits"]]
    # Larger is better on every column of M (the sense folded in); NaN counts as worst.
    M = np.column_stack([CRITERIA[c][1] * ok[CRITERIA[c][0]].to_numpy(float) for c in crit]) \
        if crit else np.zeros((len(ok), 0))
    M = np.where(np.isnan(M), -np.inf, M)
    front = _pareto_front(M)
    score = _front_scores(M[front], crit, weights)
    idx = ok.index[front]
    judged.loc[idx, "pareto"] = True
    judged.loc[idx, "design_score"] = score
    # argmax takes the first of equal scores: the objective's order
    best = idx[int(np.argmax(score))] if scored else idx[0]
    judged.loc[best, "recommended_design"] = True
    r = judged.loc[best]
    return DesignRanking("ok", f"l_r = {float(r['lr']):g} m, T = {float(r['torque']):g} N m: "
                         f"score {float(r['design_score']):.3g} on a front of {int(front.sum())} "
                         f"of {len(judged)} judged candidate(s)", judged, best, crit, weights,
                         limits)
