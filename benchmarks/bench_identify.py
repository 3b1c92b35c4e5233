"""Identification from synthetic recordings: accuracy, calibration, time, against plain scipy.

Bells: the reference scaled to 0.55, 0.68 and 1.4 of its size (mass s^3,
inertia s^5, lengths s, damping s^4.5 so that the damping per period is the
reference's; motor torque s^4), none of them the reference. Recordings made
by the simulator from the true bell:

- ``encoder drive``: a constant-drive start from rest (delivered torque 0.95
  of the commanded), 90 s at 100 Hz, angle quantised to 0.1 deg, strikes with a
  7 ms timing jitter (each trial's sampling clock offset at random within one
  sample, so that the quantisation errors differ between trials); the encoder is
  mounted anywhere on the axle and zeroed with the bell at rest to its nearest
  count, so its 0 is off the rest by up to half a count (each trial's at random;
  ``--sensor-zero rest`` puts it exactly at rest, on a count's centre);
- ``video drive``: the same start, 25 fps, 0.75 deg Gaussian noise, three
  2-second gaps, strikes with 7 ms jitter, the camera's level off the bell's rest
  by up to 0.5 deg;
- ``encoder swing-down``: motor off, the bell released from rest at 45 deg with
  the clapper free, 60 s at 100 Hz, 0.1 deg quantisation, strikes 7 ms;
- ``video swing-down``: the same, 30 fps, 1 deg noise, gaps, strikes 7 ms.

The prior is wrong by 30 % on every fitted parameter (alternately +30 % and
-30 %). For every case ``--trials`` noisy recordings are identified; per
parameter the table gives the median and worst relative error against the
truth and the share of trials whose 95 % interval holds the truth (the
interval identify reports, ``--intervals wider|linear|bootstrap|profile``, by
default identify's own; the JSON also has the share for the linearised
interval, estimate +- 1.96 standard errors). The first trial's identified bell
is checked against the true bell's settled scheme at the delivered torque. The
plain scipy reference (``scipy.optimize.least_squares`` on the residuals of the
independent ``solve_ivp`` model of ``tests/``, started from the same point as
bellopt's least squares after its physics start, the same unknowns: parameters, start
time and the recording's zero) runs once per
recording type on the 0.68 bell in the same process.

With ``--launch``, each case's first identified bell gets its optimised launch
(``optimize_launch``, at its identified delivered torque, the drive's amplitude limit
``default_amax`` of the true bell), commanded as the identified model says and run on
the true bell; its transient there is set against the true bell's own optimum.

    python benchmarks/bench_identify.py [--trials N] [--bells 0.55,0.68,1.4] [--json OUT]
                                        [--launch]
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

# one BLAS thread, as the bellopt program runs (bellopt._startup), set before numpy loads:
# several benchmark processes side by side with OpenBLAS's own threads each ran 3x slower
for _var in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from identify_tables import print_launch_table  # noqa: E402
from independent_scipy import simulate_scipy  # noqa: E402

from bellopt import classify, simulate  # noqa: E402
from bellopt.identify import identify  # noqa: E402
from bellopt.identify.fit import INTERVAL_KINDS, IdentifyOptions, _physics_start, _Problem  # noqa: E402
from bellopt.identify.synthetic import Sensor, record, true_swing  # noqa: E402
from bellopt.optimize import optimize_launch  # noqa: E402
from bellopt.optimize.launch import default_amax  # noqa: E402
from bellopt.params import Bell  # noqa: E402
from bellopt.replay import replay  # noqa: E402
from bellopt.sim.schedules import PiecewiseConstant  # noqa: E402

GAIN = 0.95


def scaled(s: float) -> Bell:
    b = Bell()
    return b.replace(M=b.M * s ** 3, m=b.m * s ** 3, B_b=b.B_b * s ** 5, B_c=b.B_c * s ** 5,
                     L=b.L * s, l=b.l * s, l_c=b.l_c * s, D_b=b.D_b * s ** 4.5,
                     D_c=b.D_c * s ** 4.5, name=f"reference x{s}")


CASES = {
    "encoder drive": dict(drive=True, dur=90.0, rate=100.0, quant=0.1, noise=0.0, gaps=0),
    "video drive": dict(drive=True, dur=90.0, rate=25.0, quant=0.0, noise=0.75, gaps=3),
    "encoder swing-down": dict(drive=False, dur=60.0, rate=100.0, quant=0.1, noise=0.0, gaps=0),
    "video swing-down": dict(drive=False, dur=60.0, rate=30.0, quant=0.0, noise=1.0, gaps=3),
}
FIT = {True: ("torque_gain", "D_b", "B_b", "D_c", "k"), False: ("D_b", "B_b", "D_c", "k")}
JITTER = 0.007
VIDEO_ZERO = 0.5  # deg: the most a camera's level is off the bell's rest


def _truth_run(bell, T, case, phase=0.0):
    # ``phase``: the sampling clock's offset, s (the recorder is not synchronised with the
    # swing), so that the quantisation errors differ from trial to trial.
    t = phase + np.arange(0.0, case["dur"] - phase, 1.0 / case["rate"])
    if case["drive"]:
        ang, heard, x0 = true_swing(bell, t, torque=GAIN * T)
    else:
        ang, heard, x0 = true_swing(bell, t, start_deg=45.0)
    return t, ang, heard, x0


def _zero(case, zrng, how: str) -> float:
    """The sensor's reading of the bell at rest, deg: an encoder mounted anywhere and
    zeroed at rest to its nearest count is off by up to half a count; a camera's level
    by up to ``VIDEO_ZERO``. ``how="rest"``: exactly 0, on a count's centre."""
    if how == "rest":
        return 0.0
    half = case["quant"] / 2 if case["quant"] else VIDEO_ZERO
    return float(zrng.uniform(-half, half))


def _noisy(t, ang, heard, case, rng, zero=0.0):
    sensor = Sensor(rate=case["rate"], quantisation=case["quant"], noise=case["noise"],
                    gaps=case["gaps"], zero=zero, strike_jitter=JITTER)
    return record(t, ang, heard, sensor, rng)


def _prior(truth, params):
    f = {p: (1.3 if i % 2 == 0 else 0.7) for i, p in enumerate(params)}
    bell = truth.replace(**{p: getattr(truth, p) * v for p, v in f.items() if p != "torque_gain"})
    return bell, GAIN * f.get("torque_gain", 1.0)


def _true_value(truth, p):
    return GAIN if p == "torque_gain" else getattr(truth, p)


def _scheme(bell, T, gain):
    res = simulate(bell, lr=0.0, torque=gain * T, t_end=2400.0)
    return classify(res, judge="settled").scheme


def _launch(bell, T, gain, amax_cmd, scheme):
    """The optimised launch of ``bell`` whose motor delivers ``gain`` times what it is
    commanded (amplitudes delivered, N m), or None."""
    res = optimize_launch(bell, lr=0.0, torque=gain * T, target=scheme, amax=gain * amax_cmd,
                          robustness=False)
    return res if res.ok else None


def _launch_check(truth, T, identified, gain_id, scheme, true_opt):
    """The launch optimised for the identified bell (with its identified delivered torque),
    commanded as that model says and run on the true bell: ``(transient on the truth, its
    settled scheme, identified bell's own optimum)``. ``true_opt``: the true optimum."""
    amax_cmd = default_amax(T, 0.0, truth)
    got = _launch(identified, T, gain_id, amax_cmd, scheme)
    if got is None:
        return math.nan, "no launch", math.nan
    # the drive commands the model's delivered amplitudes divided by its gain; the true
    # motor delivers GAIN times that
    sched = PiecewiseConstant(tuple((a, b, GAIN / gain_id * amp) for a, b, amp in got.schedule.rows))
    run = replay(truth, lr=0.0, torque=GAIN * T, schedule=sched)
    ok = run.scheme_settled == scheme
    return (run.transient_time if ok else math.inf), run.scheme_settled, got.transient_time


def _scipy_fit(rec, truth, prior, prior_gain, T, case, params):
    """Plain scipy: least_squares on the solve_ivp model's angle and strike residuals."""
    from scipy.optimize import least_squares

    prob = _Problem(rec, prior, 0.0, T if case["drive"] else None, params, IdentifyOptions(),
                    prior_gain)
    theta0 = _physics_start(prob, np.zeros(len(params) + len(prob.nuis)), [])
    sig_a, sig_s = math.radians(max(case["noise"], case["quant"] / math.sqrt(12))), JITTER
    names = [f.name for f in Bell.__dataclass_fields__.values() if f.name != "name"]

    def fun(th):
        # the same unknowns as identify's: the start time and the recording's zero too
        bell, lr, gain, x0 = prob.unpack(th)
        x0 = np.zeros(4) if x0 is None else np.asarray(x0, float)
        t0 = prob.start(th)
        j = int(np.searchsorted(rec.t, t0))
        pars = {n: getattr(bell, n) for n in names}
        out = simulate_scipy(rec.t[-1] - t0 + 1e-9, params=pars, lr=lr,
                             amplitude=gain * T if case["drive"] else 0.0, x0=tuple(x0),
                             rtol=1e-10, atol=1e-12, sample_t=rec.t[j:] - t0)
        ang = np.full(len(rec.t), x0[0])  # at rest before the start, as identify's model
        ang[j:] = out["samples"]
        ra = (ang + prob.zero(th) - rec.angle) / sig_a
        model = t0 + np.array([i["t"] for i in out["impacts"]
                               if abs(i["x_before"][3] - i["x_before"][2]) >= 0.05])
        if len(model):
            k = np.clip(np.searchsorted(model, rec.strikes), 1, len(model) - 1) \
                if len(model) > 1 else np.zeros(len(rec.strikes), int)
            d = np.minimum(np.abs(model[k] - rec.strikes), np.abs(model[k - 1] - rec.strikes)
                           if len(model) > 1 else np.inf)
        else:
            d = np.full(len(rec.strikes), 0.3)
        return np.r_[np.nan_to_num(ra, nan=1e3), np.minimum(d, 0.3) / sig_s]

    lo, hi = prob.bounds()
    t0 = time.perf_counter()
    r = least_squares(fun, np.clip(theta0, lo, hi), bounds=(lo, hi), method="trf",
                      x_scale="jac", diff_step=1e-6, max_nfev=60)
    wall = time.perf_counter() - t0
    bell, lr, gain, _ = prob.unpack(r.x)
    errs = {p: ((gain if p == "torque_gain" else getattr(bell, p)) / _true_value(truth, p) - 1)
            for p in params}
    return wall, r.nfev, errs


def _pct(v):
    return "-" if v is None else f"{100 * v:.2f} %"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--bells", default="0.55,0.68,1.4")
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--scipy", action="store_true", help="run the plain scipy reference")
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--intervals", default=IdentifyOptions().intervals, choices=INTERVAL_KINDS,
                    help="the intervals identify reports (their coverage is the table's)")
    ap.add_argument("--sensor-zero", choices=("random", "rest"), default="random",
                    help="where the sensor's 0 sits: off the bell's rest at random within "
                         "half an encoder count or a camera's level (default), or exactly at "
                         "rest on a count's centre")
    ap.add_argument("--hold-zero", action="store_true",
                    help="identify with the recording's zero held at 0 instead of fitted")
    ap.add_argument("--launch", action="store_true",
                    help="also optimise a launch for each case's first identified bell and run "
                         "it on the true bell, against the true bell's own optimum")
    args = ap.parse_args(argv)
    sizes = [float(v) for v in args.bells.split(",")]
    cases = [c.strip() for c in args.cases.split(",")]
    rows, summary = [], []
    for s in sizes:
        truth = scaled(s)
        T = 229.6 * s ** 4
        true_scheme = _scheme(truth, T, GAIN)
        true_opt = None
        if args.launch:
            got = _launch(truth, T, GAIN, default_amax(T, 0.0, truth), true_scheme)
            true_opt = got.transient_time if got is not None else math.nan
            print(f"  s={s}: true bell's optimised launch {true_opt:.2f} s ({true_scheme})",
                  flush=True)
        for name in cases:
            case = CASES[name]
            params = FIT[case["drive"]]
            prior, prior_gain = _prior(truth, params)
            rng = np.random.default_rng(int(1000 * s) + len(name))
            # the zeros from their own stream: the noise is the same whatever the zero
            zrng = np.random.default_rng(int(1000 * s) + len(name) + 7919)
            per = {p: [] for p in params}
            cover = {p: [] for p in params}
            cover_lin = {p: [] for p in params}
            walls, statuses, kept, scheme, launch = [], [], {}, None, None
            all_held = []  # per trial: every fitted parameter's interval holds the truth
            for k in range(args.trials):
                t, ang, heard, _ = _truth_run(truth, T, case, rng.uniform(0, 1 / case["rate"]))
                rec = _noisy(t, ang, heard, case, rng, _zero(case, zrng, args.sensor_zero))
                res = identify(rec, prior=prior, torque=T if case["drive"] else None,
                               motor_off=not case["drive"], prior_gain=prior_gain,
                               options=IdentifyOptions(intervals=args.intervals,
                                                       fit_zero=not args.hold_zero))
                walls.append(res.stats["wall_time"])
                statuses.append(res.status)
                for p in params:
                    tv = _true_value(truth, p)
                    if p in res.fitted:
                        per[p].append(res.estimates[p] / tv - 1)
                        lo, hi = res.intervals[p]
                        cover[p].append(lo <= tv <= hi)
                        lo, hi = res.intervals_linear[p]
                        cover_lin[p].append(lo <= tv <= hi)
                    else:
                        kept[p] = kept.get(p, 0) + 1
                all_held.append(all(cover[p][-1] for p in params if p in res.fitted))
                if k == 0:
                    # a swing-down (motor off) does not determine the motor: its bell is
                    # judged with the motor's true gain, as from a separate drive test
                    gain = res.torque_gain if res.torque_gain is not None else GAIN
                    scheme = _scheme(res.bell, T, gain)
                    if args.launch:
                        on_truth, settled, own = _launch_check(truth, T, res.bell, gain,
                                                               true_scheme, true_opt)
                        launch = {"true_optimum": true_opt, "identified_optimum": own,
                                  "on_true_bell": on_truth, "settled_on_true_bell": settled,
                                  "ratio": on_truth / true_opt, "gain_used": gain}
                        print(f"  s={s} {name}: launch for the identified bell: {own:.2f} s on "
                              f"it, {on_truth:.2f} s on the true bell ({settled}), "
                              f"{on_truth / true_opt:.3f}x the true optimum", flush=True)
                print(f"  s={s} {name} trial {k}: {res.status} {res.stats['wall_time']:.1f} s "
                      + " ".join(f"{p}={100 * (res.estimates[p] / _true_value(truth, p) - 1):+.2f}%"
                                 f"{'' if cover[p][-1] else '(out)'}"
                                 f"(se {100 * res.std_errors[p] / res.estimates[p]:.2g}%)"
                                 for p in res.fitted), flush=True)
            for p in params:
                e = np.abs(per[p])
                rows.append({"bell": s, "recording": name, "parameter": p,
                             "n_fitted": len(e), "kept_at_prior": kept.get(p, 0),
                             "median_abs_err": float(np.median(e)) if len(e) else None,
                             "max_abs_err": float(np.max(e)) if len(e) else None,
                             "coverage_95": float(np.mean(cover[p])) if cover[p] else None,
                             "coverage_95_linear": (float(np.mean(cover_lin[p]))
                                                    if cover_lin[p] else None)})
            held = sum(sum(cover[p]) for p in params)
            summary.append({"bell": s, "recording": name, "trials": args.trials,
                            # the case's intervals pooled over its parameters, and the trials
                            # where every one of them held the truth
                            "coverage_95_pooled": held / max(1, sum(len(cover[p]) for p in params)),
                            "trials_all_held": sum(all_held),
                            "sensor_zero": args.sensor_zero, "zero_fitted": not args.hold_zero,
                            "converged": statuses.count("ok"),
                            "wall_median": float(np.median(walls)), "wall_max": float(np.max(walls)),
                            "true_scheme": true_scheme, "identified_scheme": scheme,
                            "launch": launch})
            print(f"  case done: {json.dumps(summary[-1])}", flush=True)
            if args.json:  # after every case, so that a long run killed keeps what it did
                args.json.write_text(json.dumps({"rows": rows, "summary": summary}, indent=2))
    print("\n| bell | recording | parameter | median error | worst error | 95 % coverage | kept |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['bell']} | {r['recording']} | {r['parameter']} | {_pct(r['median_abs_err'])} | "
              f"{_pct(r['max_abs_err'])} | {_pct(r['coverage_95'])} of {r['n_fitted']} | "
              f"{r['kept_at_prior']} |")
    if args.launch:
        print()
        print_launch_table(summary)
    print("\n| bell | recording | converged | wall median / max | settled scheme: true / identified "
          "| intervals holding the truth, pooled | trials with every interval holding it |")
    print("|---|---|---|---|---|---|---|")
    for r in summary:
        print(f"| {r['bell']} | {r['recording']} | {r['converged']}/{r['trials']} | "
              f"{r['wall_median']:.1f} / {r['wall_max']:.1f} s | {r['true_scheme']} / "
              f"{r['identified_scheme']} | {_pct(r['coverage_95_pooled'])} | "
              f"{r['trials_all_held']} of {r['trials']} |")
    ref = []
    if args.scipy:
        s = 0.68 if 0.68 in sizes else sizes[0]
        truth, T = scaled(s), 229.6 * s ** 4
        for name in cases:
            case = CASES[name]
            params = FIT[case["drive"]]
            prior, prior_gain = _prior(truth, params)
            t, ang, heard, _ = _truth_run(truth, T, case)
            rec = _noisy(t, ang, heard, case, np.random.default_rng(7))
            t0 = time.perf_counter()
            # fit against fit: the scipy reference computes no intervals, so neither do we
            res = identify(rec, prior=prior, torque=T if case["drive"] else None,
                           motor_off=not case["drive"], prior_gain=prior_gain,
                           options=IdentifyOptions(intervals="linear"))
            ours = time.perf_counter() - t0
            wall, nfev, errs = _scipy_fit(rec, truth, prior, prior_gain, T, case, params)
            ref.append({"recording": name, "bellopt_s": ours, "bellopt_runs": res.stats["n_runs"],
                        "scipy_s": wall, "scipy_nfev": nfev, "ratio": wall / ours,
                        "scipy_errors": errs,
                        "bellopt_errors": {p: res.estimates[p] / _true_value(truth, p) - 1
                                           for p in res.fitted}})
            print(f"scipy reference, {name} (bell {s}): scipy least_squares on solve_ivp "
                  f"{wall:.1f} s ({nfev} evaluations), bellopt identify {ours:.1f} s "
                  f"({res.stats['n_runs']} model runs): {wall / ours:.1f}x; scipy errors "
                  + " ".join(f"{p}={100 * v:+.2f}%" for p, v in errs.items()), flush=True)
    if args.json:
        args.json.write_text(json.dumps({"rows": rows, "summary": summary, "scipy": ref},
                                        indent=2))


if __name__ == "__main__":
    main()
