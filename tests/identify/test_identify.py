"""Identification from a recording: synthetic recordings of a bell that is not the reference.

The recordings are made by the simulator from a known bell (the reference
scaled to 0.68 of its size), quantised and noised like an encoder; the prior
is wrong on every fitted parameter. Small sizes: tens of seconds of swing.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from bellopt.control.staged import audible
from bellopt.identify import Recording, identify, model_angles
from bellopt.identify.io import uncertainty_toml
from bellopt.params import Bell, ParameterError, save_bell
from bellopt.robust import UncertaintySet

S = 0.68


def scaled(s: float) -> Bell:
    """The reference bell at ``s`` times its size (mass s^3, inertia s^5, lengths s)."""
    b = Bell()
    return b.replace(M=b.M * s ** 3, m=b.m * s ** 3, B_b=b.B_b * s ** 5, B_c=b.B_c * s ** 5,
                     L=b.L * s, l=b.l * s, l_c=b.l_c * s, D_b=b.D_b * s ** 4.5,
                     D_c=b.D_c * s ** 4.5, name="scaled")


TRUTH = scaled(S)
T = 229.6 * S ** 4


def _encoder(ang, rng=None):
    return np.round(np.degrees(ang) / 0.1) * 0.1


def _swing_down(phi0_deg=40.0, dur=40.0, rate=50.0):
    t = np.arange(0.0, dur, 1.0 / rate)
    # Released from rest: the clapper hangs, or rests on the bell beyond the contact angle.
    p0 = math.radians(phi0_deg)
    r0 = float(np.clip(-p0, -TRUTH.alpha * (1 - 1e-6), TRUTH.alpha * (1 - 1e-6)))
    x0 = np.array([p0, p0 + r0, 0.0, 0.0])
    ang, res = model_angles(TRUTH, lr=0.0, t=t, amplitude=0.0, x0=x0)
    return t, ang, res


def _wrong(bell, names, f=1.3):
    return bell.replace(**{n: getattr(bell, n) * (f if i % 2 == 0 else 2 - f)
                           for i, n in enumerate(names)})


def test_swing_down_identifies_bearing_damping_and_inertia():
    t, ang, _ = _swing_down()
    rec = Recording.from_degrees(t, _encoder(ang))
    prior = _wrong(TRUTH, ("D_b", "B_b"))
    res = identify(rec, prior=prior, motor_off=True, fit=("D_b", "B_b"))
    assert res.ok, res.message
    for p, tol in (("D_b", 0.03), ("B_b", 0.01)):
        err = res.estimates[p] / getattr(TRUTH, p) - 1
        assert abs(err) < tol, (p, err)
        lo, hi = res.intervals[p]
        assert lo < res.estimates[p] < hi
    assert res.residual["angle_rms_deg"] < 0.1
    assert "torque_gain" not in res.fitted and res.torque_gain is None
    df = res.to_pandas()
    assert list(df.parameter) == ["D_b", "B_b"] and (df.low < df.estimate).all()
    d = json.loads(json.dumps(res.to_dict()))
    assert d["correlations"]["D_b"]["D_b"] == pytest.approx(1.0)
    assert set(d["uncertainty"]) == {"D_b", "B_b"}


@pytest.mark.parametrize("kind", ["bootstrap", "profile"])
def test_bootstrap_and_profile_intervals_hold_the_estimate_and_match_the_linearised_width(kind):
    """On a well-determined swing-down both other kinds of interval are close to the
    linearised one (within a factor 2 in width) and are reported with their refits."""
    from bellopt.identify.fit import IdentifyOptions

    t, ang, _ = _swing_down()
    rec = Recording.from_degrees(t, _encoder(ang))
    res = identify(rec, prior=_wrong(TRUTH, ("D_b", "B_b")), motor_off=True,
                   fit=("D_b", "B_b"), options=IdentifyOptions(intervals=kind))
    assert res.ok, res.message
    assert res.stats["interval_fits"] >= (20 if kind == "bootstrap" else 4)
    for p in ("D_b", "B_b"):
        lo, hi = res.intervals[p]
        llo, lhi = res.intervals_linear[p]
        assert lo < res.estimates[p] < hi
        assert 0.5 < (hi - lo) / (lhi - llo) < 2.0, (p, (lo, hi), (llo, lhi))


def test_wider_intervals_hold_both_the_linearised_and_the_bootstrap_interval():
    """``"wider"`` is, on each side, the wider end of the linearised and the bootstrap
    interval of the same fit (the bootstrap's seed fixed, so the same refits)."""
    from bellopt.cli.identify import register
    from bellopt.identify.fit import INTERVAL_KINDS, IdentifyOptions

    t, ang, _ = _swing_down()
    rec = Recording.from_degrees(t, _encoder(ang))
    kw = dict(prior=_wrong(TRUTH, ("D_b", "B_b")), motor_off=True, fit=("D_b", "B_b"))
    boot = identify(rec, **kw, options=IdentifyOptions(intervals="bootstrap"))
    wide = identify(rec, **kw, options=IdentifyOptions(intervals="wider"))
    assert wide.ok and wide.stats["interval_fits"] == boot.stats["interval_fits"] >= 20
    for p in ("D_b", "B_b"):
        (lo, hi), (blo, bhi) = wide.intervals[p], boot.intervals[p]
        llo, lhi = wide.intervals_linear[p]
        assert (lo, hi) == (min(blo, llo), max(bhi, lhi))
    # the command line offers the same kinds, with the same default
    import argparse

    sub = argparse.ArgumentParser().add_subparsers()
    register(sub)
    action = next(a for a in sub.choices["identify"]._actions if a.dest == "intervals")
    assert tuple(action.choices) == INTERVAL_KINDS
    assert action.default == IdentifyOptions().intervals


def test_drive_identifies_gain_and_damping():
    t = np.arange(0.0, 60.0, 0.02)
    ang, res = model_angles(TRUTH, lr=0.0, t=t, amplitude=0.85 * T)
    rng = np.random.default_rng(1)
    heard = audible(res.impacts, 0.05)
    rec = Recording.from_degrees(t, _encoder(ang), strikes=heard + rng.normal(0, 0.005,
                                                                                  len(heard)))
    prior = _wrong(TRUTH, ("D_b", "B_b", "D_c", "k"))
    r = identify(rec, prior=prior, torque=T)
    assert r.ok, r.message
    assert abs(r.torque_gain / 0.85 - 1) < 0.05, r.torque_gain
    assert abs(r.estimates["D_b"] / TRUTH.D_b - 1) < 0.05, r.estimates
    assert abs(r.estimates["B_b"] / TRUTH.B_b - 1) < 0.02, r.estimates
    # The uncertainty table it writes is read by the loader optimize and solve use.
    text = uncertainty_toml(r)
    import tomllib

    uset = UncertaintySet.from_table(tomllib.loads(text)["uncertainty"])
    assert set(uset.mapping) <= set(r.fitted) and "torque_gain" in uset.mapping


def test_the_recordings_zero_is_fitted():
    """A sensor whose 0 is 0.4 deg off the bell's rest (an inclinometer mounted off
    level): the fit finds the offset, its residual is the quantisation's, and the
    parameters are as good as from a sensor zeroed at rest. Held at 0, the offset
    pushes the estimates off and outside their own intervals."""
    from bellopt.identify.fit import IdentifyOptions

    t = np.arange(0.0, 60.0, 0.02)
    ang, res = model_angles(TRUTH, lr=0.0, t=t, amplitude=0.85 * T)
    heard = audible(res.impacts, 0.05)
    rng = np.random.default_rng(1)
    strikes = heard + rng.normal(0, 0.005, len(heard))
    rec = Recording.from_degrees(t, _encoder(ang + math.radians(0.4)), strikes=strikes)
    prior = _wrong(TRUTH, ("D_b", "B_b", "D_c", "k"))
    r = identify(rec, prior=prior, torque=T, options=IdentifyOptions(intervals="linear"))
    assert r.ok, r.message
    assert abs(r.nuisance["zero_deg"] - 0.4) < 0.01, r.nuisance
    assert r.residual["angle_rms_deg"] < 0.05
    assert np.allclose(r.model_angle - rec.angle, 0.0, atol=math.radians(0.15))
    for p in ("D_b", "B_b", "k"):
        assert abs(r.estimates[p] / getattr(TRUTH, p) - 1) < 0.02, (p, r.estimates[p])
    held = identify(rec, prior=prior, torque=T,
                    options=IdentifyOptions(intervals="linear", fit_zero=False))
    assert "zero" not in held.nuisance and not held.ok  # refused: its residual is 0.4 deg
    assert held.residual["angle_rms_deg"] > 2 * r.residual["angle_rms_deg"]
    outside = [p for p in ("D_b", "B_b", "D_c", "k")
               if not held.intervals[p][0] <= getattr(TRUTH, p) <= held.intervals[p][1]]
    assert outside, held.intervals


def test_parameter_without_effect_kept_at_prior_or_refused():
    # A 10 degree swing: the clapper never reaches the bell, so k changes nothing.
    t, ang, res = _swing_down(phi0_deg=10.0, dur=20.0)
    assert len(res.impacts) == 0
    rec = Recording.from_degrees(t, _encoder(ang))
    prior = _wrong(TRUTH, ("D_b", "B_b"), 1.2)
    r = identify(rec, prior=prior, motor_off=True)
    assert "k" in r.kept and r.bell.k == prior.k
    assert "k" not in r.fitted
    with pytest.raises(ParameterError, match="k is not determined.*record"):
        identify(rec, prior=prior, motor_off=True, fit=("D_b", "B_b", "k"))
    with pytest.raises(ParameterError, match="torque_gain.*constant-drive"):
        identify(rec, prior=prior, motor_off=True, fit=("torque_gain", "D_b"))


def test_recording_checks():
    t = np.linspace(0, 10, 100)
    with pytest.raises(ParameterError, match="too few samples"):
        Recording(t=t[:5], angle=np.sin(t[:5]))
    with pytest.raises(ParameterError, match="not increasing"):
        Recording(t=np.r_[t[:50], t[49:99]], angle=np.sin(t))
    with pytest.raises(ParameterError, match="look like degrees"):
        Recording(t=t, angle=40 * np.sin(t))
    with pytest.raises(ParameterError, match="look like radians"):
        Recording.from_degrees(t, 0.7 * np.sin(t))
    with pytest.raises(ParameterError, match="no motion"):
        Recording(t=t, angle=1e-4 * np.sin(t))


def _write_csv(path, t, deg, strikes=()):
    lines = ["t,angle_deg"] + [f"{float(a)!r},{float(b)!r}" for a, b in zip(t, deg)]
    lines += [f"{float(s)!r},,strike" for s in strikes]
    if strikes:
        lines[0] = "t,angle_deg,event"
        lines[1:len(t) + 1] = [ln + "," for ln in lines[1:len(t) + 1]]
    path.write_text("\n".join(lines) + "\n")


def test_cli_identify_writes_outputs(tmp_path, run_cli):
    t, ang, _ = _swing_down(dur=30.0)
    keep = (t < 10) | (t > 12)  # a gap, as a video tracker leaves
    csv = tmp_path / "rec.csv"
    _write_csv(csv, t[keep], _encoder(ang)[keep])
    prior = tmp_path / "prior.toml"
    save_bell(_wrong(TRUTH, ("D_b", "B_b"), 1.2), prior)
    code, out, err = run_cli("identify", csv, "--bell", prior, "--motor-off", "--fit", "D_b,B_b",
                             "--out", tmp_path / "id")
    assert code == 0, err
    for f in ("bell.toml", "uncertainty.toml", "fit.png", "report.json"):
        assert (tmp_path / "id" / f).is_file()
    uset = UncertaintySet.parse(str(tmp_path / "id" / "uncertainty.toml"))
    assert set(uset.mapping) == {"D_b", "B_b"} and 0 < uset.mapping["D_b"] < 0.2
    from bellopt.params import load_bell

    b = load_bell(tmp_path / "id" / "bell.toml")
    assert abs(b.D_b / TRUTH.D_b - 1) < 0.05
    zero = json.loads((tmp_path / "id" / "report.json").read_text())["nuisance"]["zero_deg"]
    assert abs(zero) < 0.05 and f"zero         {zero:.3g} deg" in out
    code, out, err = run_cli("identify", csv, "--bell", prior, "--motor-off", "--fit", "D_b,B_b",
                             "--zero-at-rest", "--out", tmp_path / "id0")
    assert code == 0, err
    assert "zero" not in json.loads((tmp_path / "id0" / "report.json").read_text())["nuisance"]


@pytest.mark.parametrize("rows, fragment", [
    ([(0.0, 1.0), (0.1, 2.0)], "too few samples"),
    ([(0.01 * i, 20 * math.sin(0.01 * i)) for i in range(40)][::-1], "not increasing"),
])
def test_cli_recording_errors(tmp_path, run_cli, rows, fragment):
    csv = tmp_path / "rec.csv"
    csv.write_text("t,angle_deg\n" + "\n".join(f"{a},{b}" for a, b in rows) + "\n")
    prior = tmp_path / "prior.toml"
    save_bell(TRUTH, prior)
    code, out, err = run_cli("identify", csv, "--bell", prior, "--motor-off", "--out",
                             tmp_path / "id")
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("bellopt: error: ") and fragment in lines[0]


def test_cli_asks_for_an_undeterminable_parameter(tmp_path, run_cli):
    t, ang, _ = _swing_down(dur=15.0)
    csv = tmp_path / "rec.csv"
    _write_csv(csv, t, _encoder(ang))
    prior = tmp_path / "prior.toml"
    save_bell(TRUTH, prior)
    code, out, err = run_cli("identify", csv, "--bell", prior, "--motor-off", "--fit",
                             "torque_gain", "--out", tmp_path / "id")
    assert code == 2 and "constant-drive start" in err and len(err.strip().splitlines()) == 1


def test_uncertainty_file_read_by_optimize_and_problem_files(tmp_path):
    from bellopt.design.problem import load_problem

    f = tmp_path / "id" / "uncertainty.toml"
    f.parent.mkdir()
    f.write_text("# from an identification\n[uncertainty]\ntorque_gain = 0.004\nD_b = 0.03\n")
    assert UncertaintySet.parse(str(f)).mapping == {"torque_gain": 0.004, "D_b": 0.03}
    prob = tmp_path / "p.toml"
    prob.write_text('name = "p"\n[bell]\n[design]\nlr = 0.0\ntorque = 229.6\n[target]\n'
                    'schemes = ["falling_2"]\n[uncertainty]\nfile = "id/uncertainty.toml"\n'
                    'plants = 8\n')
    p = load_problem(prob)
    assert p.uncertainty.mapping == {"torque_gain": 0.004, "D_b": 0.03} and p.plants == 8
    with pytest.raises(ParameterError, match="no \\[uncertainty\\] table"):
        (tmp_path / "bad.toml").write_text("[bell]\nD_b = 1.0\n")
        UncertaintySet.parse(str(tmp_path / "bad.toml"))


def test_tied_clapper_is_the_models_stuck_dynamics_at_rest_position():
    """tied_bell against the CasADi model's own one-body dynamics (stuck_rhs at r = 0)."""
    from scipy.integrate import solve_ivp

    from bellopt.identify.fit import tied_bell
    from bellopt.sim.model import build_model

    lr = 0.03
    mdl = build_model()
    p = TRUTH.vector(lr)

    def rhs(_t, y):
        xdot, _ = mdl.stuck_rhs([y[0], y[0], y[1], y[1]], p, 0.0, 1.0)
        return [y[1], float(xdot[2])]

    t = np.linspace(0.0, 12.0, 241)
    ref = solve_ivp(rhs, (0, 12.0), [0.6, 0.0], t_eval=t, rtol=1e-11, atol=1e-12).y[0]
    ang, _ = model_angles(tied_bell(TRUTH, lr), lr=lr, t=t, amplitude=0.0,
                          x0=[0.6, 0.6, 0.0, 0.0])
    assert np.max(np.abs(ang - ref)) < 1e-6


def test_tied_swing_down_identifies_inertia_and_damping_and_refuses_clapper_parameters():
    from bellopt.identify import IdentifyOptions
    from bellopt.identify.fit import tied_bell

    t = np.arange(0.0, 40.0, 0.02)
    ang, _ = model_angles(tied_bell(TRUTH, 0.0), lr=0.0, t=t, amplitude=0.0,
                          x0=[0.7, 0.7, 0.0, 0.0])
    rec = Recording.from_degrees(t, _encoder(ang))
    prior = _wrong(TRUTH, ("D_b", "B_b", "D_c"))
    opts = IdentifyOptions(clapper="tied")
    r = identify(rec, prior=prior, motor_off=True, options=opts)
    assert r.ok and set(r.fitted) == {"D_b", "B_b"} and {"D_c", "k"} <= set(r.kept)
    assert abs(r.estimates["D_b"] / TRUTH.D_b - 1) < 0.03
    assert abs(r.estimates["B_b"] / TRUTH.B_b - 1) < 0.01
    with pytest.raises(ParameterError, match="D_c cannot be determined with the clapper tied"):
        identify(rec, prior=prior, motor_off=True, fit=("D_b", "D_c"), options=opts)


def test_swing_down_from_a_moving_start_fits_the_start_state():
    from bellopt.identify import IdentifyOptions

    x0 = np.array([0.3, 0.1, 1.2, 1.6])  # mid-swing, the clapper lagging the bell
    t = np.arange(0.0, 30.0, 0.02)
    ang, _ = model_angles(TRUTH, lr=0.0, t=t, amplitude=0.0, x0=x0)
    rec = Recording.from_degrees(t, _encoder(ang))
    r = identify(rec, prior=_wrong(TRUTH, ("D_b", "B_b"), 1.2), motor_off=True,
                 fit=("D_b", "B_b"), options=IdentifyOptions(start="moving"))
    assert r.ok, r.message
    assert abs(r.estimates["D_b"] / TRUTH.D_b - 1) < 0.01
    assert abs(r.nuisance["r0"] - (x0[1] - x0[0])) < 0.01
    assert abs(r.nuisance["w0"] - x0[2]) < 0.01
