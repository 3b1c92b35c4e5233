"""Diagrams: tables, parallel = serial, failures recorded, resume, CLI, figures.

Small grids and short runs (2-minute perceived diagrams cost ~3 ms a cell);
the 38-minute behaviour is in test_diagram_earlystop.py.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import bellopt
from bellopt import ParameterError, SimulationOptions
from bellopt.diagram import (
    Axis,
    Grid,
    compare_diagrams,
    compute_diagram,
    compute_diagram_1d,
    read_diagram,
)

SMALL = Grid(x=Axis("lr", -1.2, 0.2, 0.2), y=Axis("torque", 100, 600, 100))  # 8 x 6 cells


@pytest.fixture(scope="module")
def small_perceived():
    return compute_diagram(SMALL, judge="perceived", workers=1)


def test_table_has_one_row_per_cell_and_the_documented_columns(small_perceived):
    d = small_perceived
    df = d.to_pandas()
    assert len(df) == len(SMALL) == 48
    for col in ("cell", "lr", "torque", "scheme", "impacts_per_period", "period",
                "transient_time", "max_energy_dissipated", "bell_amplitude",
                "clapper_amplitude", "sides", "courses", "t_end", "stopped_early", "status",
                "message"):
        assert col in df.columns, col
    assert list(df["cell"]) == list(range(48))
    np.testing.assert_allclose(df["lr"][:8], SMALL.x.values)
    assert set(df["scheme"]) <= set(bellopt.SCHEMES)
    assert (df["status"] == "ok").all() and (df["t_end"] == 120.0).all()
    assert d.schemes().shape == (6, 8)
    assert sum(d.counts().values()) == 48
    # the reference yoke rings (falling clapper) at every torque >= 200 within 2 minutes
    ref = df[(df["lr"] == 0.0) & (df["torque"] >= 200)]
    assert set(ref["scheme"]) <= {"falling_2", "falling_1"}, ref[["torque", "scheme"]]


def test_each_cell_equals_a_plain_simulate_and_classify(small_perceived):
    df = small_perceived.table
    for i in (0, 13, 30, 47):
        c = SMALL.cell(i)
        res = bellopt.simulate(lr=c["lr"], torque=c["torque"], t_end=120.0)
        cl = bellopt.classify(res, judge="perceived")
        row = df.iloc[i]
        assert row["scheme"] == cl.scheme
        assert row["impacts_per_period"] == cl.impacts_per_period
        if np.isfinite(cl.period):
            assert row["period"] == pytest.approx(cl.period, rel=1e-6)


def test_two_workers_give_the_same_table(small_perceived):
    d2 = compute_diagram(SMALL, judge="perceived", workers=2, chunk_size=5)
    pd.testing.assert_frame_equal(d2.table, small_perceived.table)


def test_quadratic_launch_changes_the_two_minute_diagram(small_perceived):
    q = compute_diagram(SMALL, judge="perceived", launch="quadratic", workers=2)
    diff = compare_diagrams(small_perceived, q)
    assert 0 < diff.n_changed < 48
    assert sum(diff.transitions().values()) == diff.n_changed
    # at l_r = 0 the launch has no effect (its bracket is T |l_r| = 0)
    same = diff.table[diff.table["lr"] == 0.0]
    assert not same["changed"].any()


def test_a_failing_cell_is_recorded_and_the_run_goes_on(monkeypatch):
    import bellopt.diagram._cell as dc

    real = dc._run

    def flaky(spec, bell, lr, torque):
        if torque == 300.0 and lr == -0.4:
            raise RuntimeError("boom")
        return real(spec, bell, lr, torque)

    monkeypatch.setattr(dc, "_run", flaky)
    d = compute_diagram(Grid(x=Axis("lr", -0.6, -0.2, 0.2), y=Axis("torque", 200, 300, 100)),
                        judge="perceived", workers=1)
    bad = d.table[d.table["status"] != "ok"]
    assert len(bad) == 1 and bad.iloc[0]["scheme"] == "failed"
    assert "RuntimeError: boom" in bad.iloc[0]["message"]
    assert (d.table["status"] == "ok").sum() == 5


def test_a_simulation_that_stops_early_is_recorded_with_its_status():
    opts = SimulationOptions(max_event_rate=1.0, record_zero_passages=False)
    d = compute_diagram(Grid(x=Axis("lr", 0.0, 0.1, 0.1), y=Axis("torque", 300, 300, 1)),
                        judge="perceived", simulation=opts, workers=1)
    assert (d.table["status"] == "event_rate_exceeded").all()
    assert (d.table["scheme"] == "other").all()
    assert d.table["message"].str.contains("max_event_rate").all()


def test_bad_arguments_are_rejected_before_any_work():
    with pytest.raises(ParameterError, match="judge"):
        compute_diagram(SMALL, judge="heard")
    with pytest.raises(ParameterError, match="window"):
        compute_diagram(SMALL, judge="perceived", at=30.0)
    with pytest.raises(ParameterError, match="below L"):
        compute_diagram(Grid(x=Axis("lr", 0.2, 0.3, 0.05)))
    with pytest.raises(ParameterError, match="workers"):
        compute_diagram(SMALL, judge="perceived", workers=0)


def test_out_dir_tables_and_resume_without_recomputing(tmp_path, small_perceived):
    out = tmp_path / "d"
    d = compute_diagram(SMALL, judge="perceived", workers=2, out_dir=out, chunk_size=4)
    for name in ("diagram.csv", "diagram.json", "run.json"):
        assert (out / name).is_file()
    chunks = sorted((out / "chunks").glob("chunk-*.json"))
    assert len(chunks) == 12
    back = read_diagram(out)
    assert back.grid == SMALL and back.judge == "perceived"
    pd.testing.assert_frame_equal(back.table, d.table, check_dtype=False)
    # drop three chunks: a rerun computes exactly those, keeps the others
    for f in chunks[:3]:
        f.unlink()
    stamps = {f.name: f.stat().st_mtime_ns for f in chunks[3:]}
    again = compute_diagram(SMALL, judge="perceived", workers=2, out_dir=out, chunk_size=4)
    assert again.stats["cells_resumed"] == 48 - again.stats["cells_computed"]
    assert again.stats["cells_computed"] == sum(len(json.loads(open(f).read())["cells"])
                                                for f in chunks[:3])
    assert {f.name: f.stat().st_mtime_ns for f in chunks[3:]} == stamps
    pd.testing.assert_frame_equal(again.table, d.table)
    # another run in the same directory is refused (unless overwrite)
    with pytest.raises(ParameterError, match="different run"):
        compute_diagram(SMALL, judge="perceived", launch="quadratic", out_dir=out,
                        chunk_size=4)
    compute_diagram(SMALL, judge="perceived", launch="quadratic", out_dir=out, chunk_size=4,
                    overwrite=True, workers=2)
    # a manifest that cannot be read is said to be that, not a run differing in everything
    (out / "run.json").write_text("{cut short")
    with pytest.raises(ParameterError, match="unknown run \\(run.json is unreadable") as exc:
        compute_diagram(SMALL, judge="perceived", launch="quadratic", out_dir=out,
                        chunk_size=4)
    assert "differs in" not in str(exc.value)


def test_progress_bar_shows_cells_rate_and_time_left(capsys):
    compute_diagram(Grid(x=Axis("lr", 0, 0.1, 0.1), y=Axis("torque", 200, 300, 100)),
                    judge="perceived", workers=1, progress=True)
    err = capsys.readouterr().err
    assert "4/4" in err and "cells/s" in err and "<" in err  # elapsed<remaining
    compute_diagram(Grid(x=Axis("lr", 0, 0.1, 0.1), y=Axis("torque", 200, 300, 100)),
                    judge="perceived", workers=1, progress=False)
    assert capsys.readouterr().err == ""


def test_parquet_written_when_pyarrow_is_there(tmp_path):
    pytest.importorskip("pyarrow")
    d = compute_diagram(Grid(x=Axis("lr", 0, 0.1, 0.1), y=Axis("torque", 200, 300, 100)),
                        judge="perceived", out_dir=tmp_path, workers=1)
    back = pd.read_parquet(tmp_path / "diagram.parquet")
    pd.testing.assert_frame_equal(back, d.table)


def test_a_bell_parameter_can_be_swept():
    g = Grid(x=Axis("k", 0.02, 0.2, 0.09), y=Axis("torque", 200, 400, 200), lr=0.0)
    d = compute_diagram(g, judge="perceived", workers=1)
    assert list(d.table.columns[:4]) == ["cell", "lr", "torque", "k"]
    i = 4  # k = 0.11, T = 400
    c = g.cell(i)
    res = bellopt.simulate(bellopt.heart_of_lodz().replace(k=c["k"]), lr=0.0,
                           torque=c["torque"], t_end=120.0)
    assert d.table["scheme"][i] == bellopt.classify(res, judge="perceived").scheme


def test_the_motor_zone_of_a_cos_drive_can_be_swept_past_12_degrees():
    ax = Axis("motor_zone", 0.15, 0.30, 0.15)  # 8.6 and 17.2 deg
    assert ax.label == "motor_zone [rad]"
    d = compute_diagram_1d(ax, torque=229.6, at=120.0, judge="perceived", workers=1)
    wide = bellopt.heart_of_lodz().replace(motor_zone=0.30)
    res = bellopt.simulate(wide, lr=0.0, torque=229.6, t_end=120.0)
    assert d.table["scheme"].iloc[-1] == bellopt.classify(res, judge="perceived").scheme


def test_one_parameter_diagram_indicators():
    ax = Axis("lr", -0.1, 0.2, 0.1)
    d = compute_diagram_1d(ax, torque=412.5, at=300.0, workers=1)
    assert len(d.table) == 4 and d.window == 120.0
    ind = d.indicators
    assert set(ind["indicator"]) == {"w2_at_phi2_zero", "w2_after_impact", "energy_dissipated"}
    assert (ind["t"] >= 180.0).all() and (ind["t"] <= 300.0).all()
    # check one cell against the event log of a plain run
    res = bellopt.simulate(lr=0.0, torque=412.5, t_end=300.0)
    w = res.events.window(180.0, 300.0)
    zero = w.select("clapper_zero")
    mine = ind[(ind["lr"] == 0.0) & (ind["indicator"] == "w2_at_phi2_zero")]["value"]
    np.testing.assert_allclose(np.sort(mine), np.sort(np.abs(zero.x_before[:, 3])), rtol=1e-6)
    imp = w.select("impact", "stick")
    e = ind[(ind["lr"] == 0.0) & (ind["indicator"] == "energy_dissipated")]["value"]
    np.testing.assert_allclose(np.sort(e), np.sort(imp.energy_dissipated), rtol=1e-6)
    assert d.table["scheme"][1] == bellopt.classify(res).scheme


def test_figures_are_drawn_from_results(small_perceived, tmp_path):
    from bellopt.diagram.plot import plot_diagram, plot_diagram_1d, plot_difference

    fig = plot_diagram(small_perceived)
    texts = [t.get_text() for t in fig.legends[0].get_texts()]
    assert any("falling clapper, 2 impacts/period" in t for t in texts)
    fig.savefig(tmp_path / "d.png")
    diff = compare_diagrams(small_perceived, small_perceived)
    assert diff.n_changed == 0
    plot_difference(diff).savefig(tmp_path / "diff.png")
    d1 = compute_diagram_1d(Axis("lr", 0.0, 0.1, 0.1), at=150.0, workers=1)
    plot_diagram_1d(d1).savefig(tmp_path / "d1.png")
    assert (tmp_path / "d1.png").stat().st_size > 10_000


def test_analysis_modules_do_not_import_matplotlib():
    # Every module but the plotting ones (named ``plot``) and the CLI, which draws figures.
    code = ("import sys, pkgutil, importlib, bellopt\n"
            "names = [m.name for m in pkgutil.walk_packages(bellopt.__path__, 'bellopt.')\n"
            "         if not m.name.rsplit('.', 1)[-1].startswith('plot') and m.name != 'bellopt.__main__'\n"
            "         and not m.name.endswith('__main__')]\n"
            "for n in names: importlib.import_module(n)\n"
            "print(len(names) > 20 and 'matplotlib' not in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "True"


# -- command line ------------------------------------------------------------
@pytest.mark.parametrize("argv, fragment", [
    (["--lr", "0.2", "-0.3", "0.01"], "reversed"),
    (["--lr", "-0.3", "0.2", "0"], "step must be > 0"),
    (["--lr", "-0.3", "0.3", "0.01"], "below L"),
    (["--lr", "-0.3", "0.2"], "START STOP STEP"),
    (["--torque", "-100", "600", "100"], ">= 0"),
    (["--param", "k", "0.01", "0.2", "0.01"], "sweeps 2 parameter"),
    (["--param", "colour", "0", "1", "0.5", "--lr", "0"], "cannot sweep"),
    (["--judge", "perceived", "--at", "20"], "analysis window"),
    (["--launch", "nosuch.csv"], "no such file"),
    (["--workers", "0"], "--workers"),
])
def test_cli_rejects_bad_input_before_any_work(run_cli, tmp_path, argv, fragment):
    code, out, err = run_cli("diagram", *argv, "--out", tmp_path / "o")
    assert code == 2, err
    assert err.startswith("bellopt: error: ") and fragment in err and "Traceback" not in err
    assert not (tmp_path / "o" / "chunks").exists()


def test_cli_diagram_writes_csv_and_png_and_diff(run_cli, tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    common = ["--lr", "-0.4", "0.2", "0.2", "--torque", "200", "400", "100", "--judge",
              "perceived", "--quiet"]
    code, out, err = run_cli("diagram", *common, "--out", a)
    assert code == 0, err
    assert (a / "diagram.csv").is_file() and (a / "diagram.png").stat().st_size > 10_000
    assert "12 cells" in out and "cells/s" in out
    code, out, err = run_cli("diagram", *common, "--launch", "quadratic", "--out", b)
    assert code == 0, err
    code, out, err = run_cli("diagram-diff", a, b, "--out", tmp_path / "diff.png",
                             "--csv", tmp_path / "diff.csv")
    assert code == 0, err
    assert "cells changed" in out and (tmp_path / "diff.png").is_file()
    diff = pd.read_csv(tmp_path / "diff.csv")
    assert len(diff) == 12 and set(diff.columns) >= {"scheme_a", "scheme_b", "changed"}
    code, out, err = run_cli("diagram-diff", a, tmp_path / "nope", "--out",
                             tmp_path / "x.png")
    assert code == 2 and "no such diagram" in err


def test_cli_diagram_1d(run_cli, tmp_path):
    code, out, err = run_cli("diagram-1d", "--torque", "412.5", "--lr", "-0.1", "0.1",
                             "0.1", "--at", "200", "--quiet", "--out", tmp_path)
    assert code == 0, err
    for name in ("diagram_1d.csv", "diagram_1d_indicators.csv", "diagram_1d.png"):
        assert (tmp_path / name).is_file(), name
    cells = pd.read_csv(tmp_path / "diagram_1d.csv")
    assert list(cells["lr"]) == [-0.1, 0.0, 0.1] and (cells["torque"] == 412.5).all()
    back = read_diagram(tmp_path)
    assert back.grid.y is None and len(back.indicators) > 100


def _bellopt_cmd():
    exe = Path(sys.executable).with_name("bellopt")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "bellopt.cli"]


def test_killed_run_resumes_to_the_identical_table(tmp_path):
    """Kill a real CLI run after a few chunks, run the same command again, and
    compare with an uninterrupted run."""
    out = tmp_path / "killed"
    argv = ["diagram", "--lr", "-0.9", "0.2", "0.1", "--torque", "200", "500", "100",
            "--at", "1200", "--no-early-stop", "--workers", "1", "--chunk-size", "2",
            "--quiet", "--out", str(out)]  # 48 cells, 24 chunks of ~50 ms
    proc = subprocess.Popen(_bellopt_cmd() + argv, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, start_new_session=True)
    deadline = time.time() + 120
    chunk_dir = out / "chunks"
    while time.time() < deadline and proc.poll() is None:
        if chunk_dir.is_dir() and len(list(chunk_dir.glob("chunk-*.json"))) >= 4:
            break
        time.sleep(0.005)
    assert proc.poll() is None, "the run ended before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    done = sorted(chunk_dir.glob("chunk-*.json"))
    assert 4 <= len(done) < 24 and not (out / "diagram.csv").exists()
    stamps = {f.name: f.stat().st_mtime_ns for f in done}
    again = subprocess.run(_bellopt_cmd() + argv, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    assert f"({2 * len(done)} resumed" in again.stdout
    assert {f.name: f.stat().st_mtime_ns for f in done} == stamps  # not recomputed
    ref = compute_diagram(Grid(x=Axis("lr", -0.9, 0.2, 0.1), y=Axis("torque", 200, 500, 100)),
                          at=1200.0, early_stop=None, chunk_size=2, out_dir=tmp_path / "ref")
    assert (out / "diagram.csv").read_bytes() == (tmp_path / "ref" / "diagram.csv").read_bytes()
    assert len(ref) == 48


# -- the Simulator additions the diagrams use ----------------------------------
def test_recording_switched_on_mid_run_logs_what_a_full_run_logs():
    from bellopt.sim.simulator import Simulator

    full = bellopt.simulate(lr=0.0, torque=300.0, t_end=200.0)
    sim = Simulator(lr=0.0, torque=300.0,
                    options=SimulationOptions(record_turns=False, record_zero_passages=False))
    sim.advance(137.3)  # inside a swing, not at an event
    assert sim.events_since(0.0).count("clapper_turn") == 0
    sim.set_recording(turns=True, zero_passages=True)
    sim.advance(200.0)
    mine = sim.events_since(140.0)
    ref = full.events.window(140.0)
    for kind in ("bell_turn", "clapper_turn", "clapper_zero", "impact", "zone_enter"):
        a, b = mine.select(kind), ref.select(kind)
        assert len(a) == len(b), kind
        np.testing.assert_allclose(a.t, b.t, atol=1e-6)
        np.testing.assert_array_equal(a.side, b.side)
    # nothing spurious at the switch: the first recorded turn is a real one
    first = sim.events_since(137.3).select("clapper_turn")
    np.testing.assert_allclose(first.x_before[:, 3], 0.0, atol=1e-9)
    sim.set_recording(turns=False, zero_passages=False)
    sim.advance(260.0)
    assert sim.events_since(200.0 + 1e-9).count("clapper_turn") == 0
    assert len(sim.events_since(150.0)) == len(sim.events.window(150.0))


def test_the_launch_keyword_and_its_deprecated_name():
    """``schedule=`` still works, with a DeprecationWarning; both names are an error."""
    with pytest.warns(DeprecationWarning, match="use launch="):
        d = compute_diagram(SMALL, judge="perceived", schedule="quadratic", workers=1)
    assert "Quadratic" in d.launch
    with pytest.warns(DeprecationWarning, match="Diagram.launch"):
        assert d.schedule == d.launch
    with pytest.raises(ParameterError, match="give launch= only"):
        compute_diagram(SMALL, judge="perceived", launch="quadratic", schedule="quadratic")
    with pytest.raises(ParameterError, match="give launch= only"):
        compute_diagram_1d(launch="quadratic", schedule="quadratic")
