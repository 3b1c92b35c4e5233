"""Synthetic recordings (what a sensor would record of a model bell) and the shipped
example recordings that ``bellopt identify`` is tried on."""
from __future__ import annotations

import dataclasses
import importlib.util
import json
import math
from pathlib import Path

import numpy as np
import pytest

from bellopt.identify import ENCODER, VIDEO, Sensor, read_recording, synthetic_recording
from bellopt.identify.synthetic import GAP_LENGTH, record, true_swing
from bellopt.params import Bell, ParameterError, read_bell

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "examples" / "data"


def _make_recordings():
    spec = importlib.util.spec_from_file_location("make_recordings", DATA / "make_recordings.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_sensor_counts_zero_and_gaps():
    t = np.arange(0.0, 60.0, 0.01)
    ang = np.radians(30.0) * np.cos(2.0 * t)
    sensor = Sensor(rate=100.0, quantisation=0.1, zero=0.03, gaps=2, strike_jitter=0.01)
    heard = np.arange(1.0, 59.0, 1.5)
    rec = record(t, ang, heard, sensor, np.random.default_rng(0))
    deg = np.degrees(rec.angle)
    # whole counts of 0.1 deg, the true angle plus the zero within half a count
    assert np.allclose(np.round(deg / 0.1) * 0.1, deg, atol=1e-9)
    true = np.degrees(np.interp(rec.t, t, ang)) + 0.03
    assert np.max(np.abs(deg - true)) <= 0.05 + 1e-9
    assert len(t) - len(rec.t) == pytest.approx(2 * GAP_LENGTH * 100, abs=4)
    jitter = rec.strikes - heard
    assert 0.005 < np.std(jitter) < 0.015


def test_no_microphone_no_strikes_and_noise_level():
    t = np.arange(0.0, 40.0, 1 / 25)
    ang = np.radians(20.0) * np.sin(3.0 * t)
    rec = record(t, ang, np.array([1.0, 2.0]), Sensor(rate=25.0, noise=0.75),
                 np.random.default_rng(1))
    assert len(rec.strikes) == 0
    assert np.std(np.degrees(rec.angle - ang)) == pytest.approx(0.75, rel=0.1)


def test_synthetic_swing_down_starts_at_rest_with_the_clapper_on_the_bell():
    bell = Bell()
    t = np.arange(0.0, 20.0, 0.01)
    ang, heard, x0 = true_swing(bell, t, start_deg=-35.0)
    assert ang[0] == pytest.approx(math.radians(-35.0))
    assert x0[1] - x0[0] == pytest.approx(bell.alpha, rel=1e-5)  # resting on the low side
    assert len(heard) > 0
    rec = synthetic_recording(bell, duration=20.0, sensor=VIDEO, start_deg=35.0, seed=3)
    assert rec.t[0] == 0.0 and len(rec.strikes) > 0
    again = synthetic_recording(bell, duration=20.0, sensor=VIDEO, start_deg=35.0, seed=3)
    assert np.array_equal(rec.angle, again.angle)


@pytest.mark.parametrize("kwargs, fragment", [
    (dict(start_deg=40.0, torque=100.0), "motor off"),
    (dict(start_deg=95.0), "between 0 and 90"),
    (dict(duration=5.0), "must exceed 10 s"),
])
def test_synthetic_recording_refuses(kwargs, fragment):
    kw = dict(duration=30.0, sensor=ENCODER) | kwargs
    with pytest.raises(ParameterError, match=fragment):
        synthetic_recording(Bell(), **kw)


def test_sensor_checks_its_fields():
    with pytest.raises(ParameterError, match="Sensor.rate"):
        Sensor(rate=0.0)
    with pytest.raises(ParameterError, match="Sensor.gaps"):
        Sensor(rate=25.0, gaps=2.5)
    with pytest.raises(ParameterError, match="Sensor.strike_jitter"):
        dataclasses.replace(ENCODER, strike_jitter=-1.0)


def test_recording_csv_round_trip(tmp_path):
    rec = synthetic_recording(Bell(), duration=15.0, sensor=VIDEO, start_deg=30.0, seed=5)
    rec.to_csv(tmp_path / "r.csv")
    back = read_recording(tmp_path / "r.csv")
    assert np.allclose(back.t, rec.t, rtol=1e-9) and np.allclose(back.angle, rec.angle, atol=1e-9)
    assert np.allclose(back.strikes, rec.strikes, atol=1e-8)


@pytest.mark.parametrize("name", ["swing_down_800kg.csv", "drive_800kg.csv"])
def test_shipped_recordings_are_what_the_script_makes(tmp_path, name):
    _make_recordings().main(tmp_path)
    made, shipped = read_recording(tmp_path / name), read_recording(DATA / name)
    assert np.array_equal(made.t, shipped.t)
    # one count apart at most, and only where a rounding sits on a count's edge
    diff = np.abs(np.degrees(made.angle - shipped.angle))
    assert np.max(diff) < 0.1 + 1e-9 and np.mean(diff > 1e-9) < 1e-3
    assert len(made.strikes) == len(shipped.strikes)
    assert np.max(np.abs(made.strikes - shipped.strikes)) < 1e-6


def test_identify_finds_the_tower_bell_in_the_shipped_recordings(tmp_path, run_cli):
    mod = _make_recordings()
    truth = mod.tower_bell()
    code, out, err = run_cli("identify", DATA / "swing_down_800kg.csv", "--bell", mod.PRIOR,
                             "--motor-off", "--out", tmp_path / "id")
    assert code == 0, err
    report = json.loads((tmp_path / "id" / "report.json").read_text())
    for p, (lo, hi) in report["intervals_95"].items():
        assert lo <= getattr(truth, p) <= hi, (p, lo, hi, getattr(truth, p))
    assert set(report["intervals_95"]) == {"D_b", "B_b", "D_c", "k"}
    alpha = next(ln for ln in (tmp_path / "id" / "bell.toml").read_text().splitlines()
                 if ln.startswith("alpha ="))
    assert alpha.endswith(f"; {math.degrees(truth.alpha):.6g} deg")  # angles in degrees too
    sources = read_bell(tmp_path / "id" / "bell.toml").sources  # its [provenance] table
    assert sources["D_b"].startswith("fitted to swing_down_800kg.csv, 95 % interval")
    # a value not fitted keeps the prior file's own provenance (bellopt bell computed M)
    assert sources["M"].startswith("prior (not fitted), computed: bell mass 800 kg")
    # the drive start, from the swing-down's bell: the motor's gain besides
    code, out, err = run_cli("identify", DATA / "drive_800kg.csv", "--bell",
                             tmp_path / "id" / "bell.toml", "--torque", mod.COMMANDED,
                             "--out", tmp_path / "start")
    assert code == 0, err
    report = json.loads((tmp_path / "start" / "report.json").read_text())
    assert set(report["intervals_95"]) == {"torque_gain", "D_b", "B_b", "D_c", "k"}
    again = read_bell(tmp_path / "start" / "bell.toml").sources  # identified twice
    assert again["M"] == sources["M"] and again["k"].startswith("fitted to drive_800kg.csv")
    for p, (lo, hi) in report["intervals_95"].items():
        true = mod.TRUE_GAIN if p == "torque_gain" else getattr(truth, p)
        assert lo <= true <= hi, (p, lo, hi, true)


def test_identify_shows_its_steps_on_a_terminal(capsys):
    from bellopt import _progress
    from bellopt.identify import identify

    bell = Bell()
    rec = synthetic_recording(bell, duration=20.0, sensor=ENCODER, start_deg=40.0, seed=2)
    with _progress.showing(True):
        res = identify(rec, prior=bell.replace(D_b=1.2 * bell.D_b), motor_off=True,
                       fit=("D_b", "B_b"))
    err = capsys.readouterr().err
    assert res.status == "ok"
    assert "identify: least squares on" in err and "identify: bootstrap refit 20 of 20" in err
    # the report's log is the fit's steps, not the bar's extra lines
    assert not any("bootstrap refit" in step for step in res.tried)
    identify(rec, prior=bell, motor_off=True, fit=("D_b", "B_b"))
    assert capsys.readouterr().err == ""  # a library caller sees nothing
