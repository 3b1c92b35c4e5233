"""Merge the JSON files of ``bench_identify.py`` runs into the Markdown tables of the docs.

A case (bell, recording type) in a later file replaces the same case in an earlier one.

    python benchmarks/identify_tables.py results/identify/calibration_*.json
"""
from __future__ import annotations

import json
import math
import sys

from scipy.stats import binom

ORDER = ("encoder drive", "video drive", "encoder swing-down", "video swing-down")
PARAMS = ("torque_gain", "D_b", "B_b", "D_c", "k")


def _pct(v):
    return "-" if v is None else f"{100 * v:.2f} %"


def _latest(items, key):
    out = {}
    for r in items:
        out[key(r)] = r  # later files win
    return sorted(out.values(), key=lambda r: (ORDER.index(r["recording"]), r["bell"]))


def print_launch_table(summary) -> None:
    """The ``--launch`` check of each case (``summary`` rows of ``bench_identify.py``)."""
    print("| recording | bell | true optimum | launch for the identified bell: on it / on "
          "the true bell (settles in) | ratio |")
    print("|---|---|---|---|---|")
    for r in summary:
        la = r.get("launch")
        if la:
            print(f"| {r['recording']} | {r['bell']} | {la['true_optimum']:.2f} s | "
                  f"{la['identified_optimum']:.2f} / {la['on_true_bell']:.2f} s "
                  f"({la['settled_on_true_bell']}) | {la['ratio']:.4f} |")


def _print_pooled(pool, which) -> None:
    """Trials whose interval holds the truth, pooled over the bells: ``pool[(recording,
    parameter)]`` is ``[hits, fitted, linearised hits]``; ``which`` picks the hits."""
    print("| recording | " + " | ".join(PARAMS) + " |")
    print("|---|" + "---|" * len(PARAMS))
    for rec in ORDER:
        cells = [f"{pool[(rec, p)][which]}/{pool[(rec, p)][1]}" if (rec, p) in pool else "n/a"
                 for p in PARAMS]
        print(f"| {rec} | " + " | ".join(cells) + " |")


def _print_cases(summary) -> None:
    """One row per case; with the case's intervals pooled over its parameters and the
    trials in which every one of them held the truth, where the files have them."""
    pooled = all("coverage_95_pooled" in r for r in summary)
    print("| recording | bell | converged | wall median / max | settled scheme true / identified |"
          + (" intervals holding the truth, pooled | trials with every interval holding it |"
             if pooled else ""))
    print("|---|---|---|---|---|" + ("---|---|" if pooled else ""))
    for r in summary:
        print(f"| {r['recording']} | {r['bell']} | {r['converged']}/{r['trials']} | "
              f"{r['wall_median']:.1f} / {r['wall_max']:.1f} s | {r['true_scheme']} / "
              f"{r['identified_scheme']} |"
              + (f" {_pct(r['coverage_95_pooled'])} | {r['trials_all_held']}/{r['trials']} |"
                 if pooled else ""))


def main(argv=None):
    files = sys.argv[1:] if argv is None else argv
    rows, summary = [], []
    for f in files:
        with open(f) as fh:
            d = json.load(fh)
        rows += d["rows"]
        summary += d["summary"]
    rows = _latest(rows, lambda r: (r["bell"], r["recording"], r["parameter"]))
    summary = _latest(summary, lambda r: (r["bell"], r["recording"]))
    by = {}
    for r in rows:
        by.setdefault((r["recording"], r["bell"]), {})[r["parameter"]] = r
    print("| recording | bell | " + " | ".join(f"{p}: median / worst error, in 95 %"
                                               for p in PARAMS) + " |")
    print("|---|---|" + "---|" * len(PARAMS))
    pool = {}
    for (rec, bell), d in by.items():
        cells = []
        for p in PARAMS:
            r = d.get(p)
            if r is None:
                cells.append("n/a")
                continue
            hit = round(r["coverage_95"] * r["n_fitted"]) if r["coverage_95"] is not None else 0
            a = pool.setdefault((rec, p), [0, 0, 0])
            a[0] += hit
            a[1] += r["n_fitted"]
            if r.get("coverage_95_linear") is not None:
                a[2] += round(r["coverage_95_linear"] * r["n_fitted"])
            kept = f" (kept {r['kept_at_prior']})" if r["kept_at_prior"] else ""
            cells.append(f"{_pct(r['median_abs_err'])} / {_pct(r['max_abs_err'])}, "
                         f"{hit}/{r['n_fitted']}{kept}")
        print(f"| {rec} | {bell} | " + " | ".join(cells) + " |")
    print()
    _print_cases(summary)
    print()
    _print_pooled(pool, 0)
    if any(a[2] for a in pool.values()):
        print("\nThe linearised intervals (estimate +- 1.96 standard errors) of the same fits:\n")
        _print_pooled(pool, 2)
    if any(r.get("launch") for r in summary):
        print()
        print_launch_table(summary)
    hits = sum(a[0] for a in pool.values())
    total = sum(a[1] for a in pool.values())
    low = [(rec, bell, p, by[(rec, bell)][p]["coverage_95"]) for (rec, bell) in by
           for p in PARAMS if p in by[(rec, bell)] and by[(rec, bell)][p]["coverage_95"] < 0.9]
    lin = sum(a[2] for a in pool.values())
    n_cells = sum(1 for d in by.values() for p in PARAMS if p in d)
    trials = max((r["n_fitted"] for d in by.values() for r in d.values()), default=0)
    # how many cells calibrated 95 % intervals would leave below 90 % by chance alone
    chance = n_cells * binom.cdf(math.ceil(0.9 * trials) - 1, trials, 0.95) if trials else 0
    low_lin = [(rec, bell, p) for (rec, bell) in by for p in PARAMS
               if p in by[(rec, bell)] and (by[(rec, bell)][p].get("coverage_95_linear") or 1) < 0.9]
    print()
    print(f"{hits} of {total} intervals ({100 * hits / max(total, 1):.1f} %) hold the truth "
          f"(linearised intervals: {lin}, {100 * lin / max(total, 1):.1f} %); below 90 % of "
          f"its trials: {len(low)} of {n_cells} cells (exact 95 % intervals: {chance:.1f} "
          "expected by chance): " + (", ".join(f"{rec} {bell} {p} {100 * c:.0f} %"
                                              for rec, bell, p, c in low) or "none")
          + (f"; linearised: {len(low_lin)} cells below 90 %" if lin else ""))


if __name__ == "__main__":
    main()
