"""Validation of a launch schedule by the event-driven simulator.

Every optimised schedule is replayed from rest: the transient time is the
classifier's (:func:`bellopt.classify.transient_time` on a run of
``t_settle`` seconds), the scheme is judged at 2 minutes (perceived) and at
the end of the run (settled); both must be the target. The robustness check
replays the same time table with ``T`` and ``l_r`` perturbed by +-5 %
(``l_r = 0`` is perturbed by +-5 % of the bell's ``L``, since 5 % of zero is
no perturbation).
"""
from __future__ import annotations

import math

from ..classify import DEFAULT_AT, classify
from ..sim.simulator import Simulator

__all__ = ["replay", "validate_schedule", "PERTURBATION"]

#: Relative size of the robustness perturbations.
PERTURBATION = 0.05


def replay(bell, *, lr, torque, schedule, t_settle: float = DEFAULT_AT["settled"],
           t_perceived: float = DEFAULT_AT["perceived"]):
    """Simulate from rest; classify at ``t_perceived`` (perceived) and at ``t_settle`` (settled).

    Returns
    -------
    dict
        ``status``, ``transient_time`` (s, NaN if not periodic), ``scheme_2min``,
        ``scheme_settled``, ``period`` (s), and ``result`` (the SimulationResult).
    """
    sim = Simulator(bell, lr=lr, torque=torque, schedule=schedule)
    sim.advance(t_perceived)
    c2 = classify(sim.result(), judge="perceived")
    sim.advance(t_settle)
    res = sim.result()
    c = classify(res)
    return {"status": res.status, "transient_time": c.transient_time, "scheme_2min": c2.scheme,
            "scheme_settled": c.scheme, "period": c.period, "result": res}


def validate_schedule(bell, *, lr, torque, schedule, target: str, robustness: bool = True,
                      t_settle: float = DEFAULT_AT["settled"]) -> dict:
    """Replay ``schedule`` and judge it against ``target``.

    Returns
    -------
    dict
        ``passed`` (bool), ``transient_time`` (s), ``scheme_2min``, ``scheme_settled``,
        ``reasons`` (why it failed), ``robustness`` (list of dicts per perturbed
        run: ``parameter``, ``value``, ``reached``, ``scheme_settled``,
        ``transient_time``), ``robust`` (all perturbed runs reach the target).
    """
    r = replay(bell, lr=lr, torque=torque, schedule=schedule, t_settle=t_settle)
    reasons = []
    if r["status"] != "ok":
        reasons.append(f"the replay stopped early ({r['status']})")
    if r["scheme_settled"] != target:
        reasons.append(f"the replay settles in {r['scheme_settled']}, not {target}")
    if r["scheme_2min"] != target:
        reasons.append(f"at 2 minutes the replay is perceived as {r['scheme_2min']}, not {target}")
    if not math.isfinite(r["transient_time"]):
        reasons.append("no transient time: the end of the replay is not periodic")
    out = {"passed": not reasons, "transient_time": r["transient_time"],
           "scheme_2min": r["scheme_2min"], "scheme_settled": r["scheme_settled"],
           "reasons": reasons, "robustness": [], "robust": None}
    if robustness:
        dl = PERTURBATION * (abs(lr) if lr != 0 else bell.L)
        cases = [("torque", torque * (1 - PERTURBATION)), ("torque", torque * (1 + PERTURBATION)),
                 ("lr", lr - dl), ("lr", lr + dl)]
        for name, v in cases:
            kw = {"lr": lr, "torque": torque}
            kw[name] = v
            try:
                q = replay(bell, schedule=schedule, t_settle=t_settle, **kw)
            except ValueError as exc:  # e.g. l_r beyond L
                out["robustness"].append({"parameter": name, "value": v, "reached": False,
                                          "note": str(exc)})
                continue
            out["robustness"].append({
                "parameter": name, "value": v,
                "reached": q["scheme_settled"] == target and q["status"] == "ok",
                "scheme_2min": q["scheme_2min"], "scheme_settled": q["scheme_settled"],
                "transient_time": q["transient_time"]})
        out["robust"] = all(c["reached"] for c in out["robustness"])
    return out
