"""End-to-end tests of the ``bellopt`` command line (bellopt/cli.py).

Most tests drive :func:`bellopt.cli.main` in-process (it returns the exit
code); a few run the installed console script in a subprocess to prove that
user errors give exit code 2, one line on stderr and no traceback.
"""
from __future__ import annotations

import csv
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import bellopt

IMPACT_KEYS = {"t", "side", "w1_before", "w2_before", "w1_after", "w2_after", "energy_dissipated"}


def _console_script() -> list[str]:
    exe = Path(sys.executable).with_name("bellopt")
    if exe.exists():
        return [str(exe)]
    found = shutil.which("bellopt")
    if found:
        return [found]
    return [sys.executable, "-m", "bellopt.cli"]


def assert_user_error(code, err, *fragments):
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("bellopt: error: "), err
    assert "Traceback" not in err
    for f in fragments:
        assert f in lines[0], (f, err)


# -- success paths -----------------------------------------------------------
def test_version(run_cli):
    code, out, _ = run_cli("--version")
    assert code == 0
    assert out.strip() == f"bellopt {bellopt.__version__}"


def test_help_returns_zero(run_cli):
    code, out, _ = run_cli("simulate", "--help")
    assert code == 0
    assert "--duration" in out and "--events" in out


def test_simulate_json(run_cli):
    code, out, err = run_cli("simulate", "--duration", "120", "--json")
    assert code == 0, err
    d = json.loads(out)  # exactly one JSON object on stdout
    assert d["status"] == "ok"
    assert isinstance(d["impacts"], list) and len(d["impacts"]) > 10
    for imp in d["impacts"]:
        assert IMPACT_KEYS <= set(imp)
        assert imp["side"] in (-1, 1)
        assert imp["energy_dissipated"] >= 0
    times = [imp["t"] for imp in d["impacts"]]
    assert times == sorted(times) and 0 < times[0] and times[-1] <= 120
    assert isinstance(d["sticks"], int)
    assert len(d["final_state"]) == 4
    # the CLI's defaults are the reference bell, l_r = 0, T = 229.6 N m, constant drive
    ref = bellopt.simulate(t_end=120.0)
    assert len(d["impacts"]) == len(ref.impacts)
    assert d["final_state"] == pytest.approx(list(ref.x), abs=1e-12)


def test_simulate_events_csv_and_summary(run_cli, tmp_path):
    path = tmp_path / "new" / "dir" / "events.csv"  # missing directories are created
    code, out, err = run_cli("simulate", "--lr", "-0.2", "--torque", "300",
                             "--duration", "90", "--launch", "quadratic", "--events", str(path))
    assert code == 0, err
    ref = bellopt.simulate(lr=-0.2, torque=300, t_end=90.0, launch="quadratic")
    with path.open(newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == len(ref.events) > 0  # one row per event
    assert {"t", "kind", "side"} | IMPACT_KEYS <= set(rows[0])
    kinds = [r["kind"] for r in rows]
    assert kinds.count("impact") == ref.events.count("impact")
    assert set(kinds) <= set(bellopt.sim.EVENT_KINDS)
    # human summary
    assert "status: ok" in out
    assert f"impacts: {ref.events.count('impact')} " in out
    assert "final state:" in out and "wall time:" in out


def test_simulate_launch_csv(run_cli, tmp_path):
    sched = tmp_path / "launch.csv"
    sched.write_text("t_start,t_end,amplitude\n0,30,400\n")
    code, out, err = run_cli("simulate", "--duration", "40", "--launch", str(sched),
                             "--json")
    assert code == 0, err
    ref = bellopt.simulate(t_end=40.0, launch=str(sched))
    assert json.loads(out)["final_state"] == pytest.approx(list(ref.x), abs=1e-12)


def test_simulate_bell_file(run_cli, tmp_path):
    bell = tmp_path / "bell.toml"
    bell.write_text("[bell]\nbase = \"reference\"\nname = \"lighter clapper\"\nm = 40.0\n")
    code, out, err = run_cli("simulate", "--duration", "30", "--bell", str(bell), "--json")
    assert code == 0, err
    ref = bellopt.simulate(bellopt.heart_of_lodz().replace(m=40.0, name="x"), t_end=30.0)
    assert json.loads(out)["final_state"] == pytest.approx(list(ref.x), abs=1e-12)


def test_classify_reference_bell_is_falling_2(run_cli):
    pytest.importorskip("bellopt.classify")
    code, out, err = run_cli("classify", "--at", "2400", "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["scheme"] == "falling_2"
    assert d["impacts_per_period"] == 2
    assert d["period"] > 0
    assert "transient_time" in d
    assert d["lr"] == 0 and d["torque"] == pytest.approx(229.6)
    assert d["at"] == 2400 and d["launch"] == "constant"


def test_classify_human(run_cli):
    pytest.importorskip("bellopt.classify")
    code, out, err = run_cli("classify", "--at", "600", "--judge", "perceived")
    assert code == 0, err
    first, *rest = out.strip().splitlines()
    assert first.split()[0] in ("falling_2", "falling_1", "flying_2", "flying_1", "double_kiss",
                                "sticking", "no_impact", "other")
    assert any("period" in line for line in rest)


def test_plot_motion_writes_png(run_cli, tmp_path):
    out_png = tmp_path / "figs" / "motion.png"
    code, out, err = run_cli("plot-motion", "--at", "300", "--window", "10",
                             "--out", str(out_png))
    assert code == 0, err
    data = out_png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(data) > 20_000
    assert str(out_png) in out


def test_plot_motion_function():
    pytest.importorskip("matplotlib")
    from bellopt.sim.plot import plot_motion

    res = bellopt.simulate(lr=0.2, torque=300, t_end=200.0, sample_rate=100)  # sticks and releases
    fig = plot_motion(res, window=15.0)
    assert len(fig.axes) == 4
    labels = [t.get_text() for leg in fig.legends for t in leg.get_texts()]
    assert any(lab.startswith("impact") for lab in labels)
    assert any(lab.startswith("stick") for lab in labels)
    assert fig.axes[3].get_xlim() == pytest.approx((185.0, 200.0))
    with pytest.raises(bellopt.ParameterError, match="sample_rate"):
        plot_motion(bellopt.simulate(t_end=10.0))


# -- user errors: exit 2, one line, no traceback ----------------------------------
@pytest.fixture
def bad_files(tmp_path):
    unknown_key = tmp_path / "unknown_key.toml"
    unknown_key.write_text("[bell]\nM = 2633.0\nclapper_mass = 57.4\n")
    not_toml = tmp_path / "broken.toml"
    not_toml.write_text("M = = 3\n")
    bad_value = tmp_path / "bad_value.toml"
    bad_value.write_text("base = \"reference\"\nalpha = 2.0\n")
    bad_header = tmp_path / "bad_header.csv"
    bad_header.write_text("start,end,torque\n0,10,300\n")
    bad_number = tmp_path / "bad_number.csv"
    bad_number.write_text("t_start,t_end,amplitude\n0,ten,300\n")
    bad_rows = tmp_path / "bad_rows.csv"
    bad_rows.write_text("t_start,t_end,amplitude\n10,5,300\n")
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    return dict(unknown_key=unknown_key, not_toml=not_toml, bad_value=bad_value,
                bad_header=bad_header, bad_number=bad_number, bad_rows=bad_rows,
                a_file=a_file, tmp=tmp_path)


ERROR_CASES = {
    "torque_not_a_number": (["simulate", "--duration", "10", "--torque", "abc"], ["--torque", "abc"]),
    "torque_negative": (["simulate", "--duration", "10", "--torque", "-5"], ["--torque"]),
    "duration_negative": (["simulate", "--duration", "-1"], ["--duration"]),
    "duration_nan": (["simulate", "--duration", "nan"], ["--duration"]),
    "duration_inf": (["simulate", "--duration", "inf"], ["--duration"]),
    "duration_missing": (["simulate"], ["--duration"]),
    "at_zero": (["classify", "--at", "0"], ["--at"]),
    "window_negative": (["plot-motion", "--at", "10", "--window", "-3", "--out", "{tmp}/f.png"],
                        ["--window"]),
    "lr_too_high": (["simulate", "--duration", "10", "--lr", "0.3"], ["--lr", "L="]),
    "unknown_command": (["ring"], ["ring"]),
    "bad_judge": (["classify", "--at", "10", "--judge", "loud"], ["--judge"]),
    "missing_bell": (["simulate", "--duration", "10", "--bell", "{tmp}/nope.toml"],
                     ["nope.toml", "no such bell file"]),
    "bell_unknown_key": (["simulate", "--duration", "10", "--bell", "{unknown_key}"],
                         ["unknown key", "clapper_mass"]),
    "bell_not_toml": (["classify", "--at", "10", "--bell", "{not_toml}"], ["not valid TOML"]),
    "bell_bad_value": (["simulate", "--duration", "10", "--bell", "{bad_value}"], ["alpha"]),
    "launch_bad_header": (["simulate", "--duration", "10", "--launch", "{bad_header}"],
                          ["t_start,t_end,amplitude"]),
    "launch_bad_number": (["simulate", "--duration", "10", "--launch", "{bad_number}"],
                          ["not a number"]),
    "launch_bad_rows": (["simulate", "--duration", "10", "--launch", "{bad_rows}"], ["row 1"]),
    "launch_missing": (["simulate", "--duration", "10", "--launch", "{tmp}/nope.csv"],
                       ["--launch", "nope.csv"]),
    "out_unwritable": (["plot-motion", "--at", "10", "--out", "{a_file}/fig.png"], ["--out"]),
    "out_bad_suffix": (["plot-motion", "--at", "10", "--out", "{tmp}/fig.xyz"], ["--out", ".png"]),
    "events_is_directory": (["simulate", "--duration", "10", "--events", "{tmp}"],
                            ["--events", "directory"]),
    "events_unwritable": (["simulate", "--duration", "10", "--events", "{a_file}/ev.csv"],
                          ["--events"]),
}


@pytest.mark.parametrize("case", list(ERROR_CASES))
def test_user_errors(run_cli, bad_files, case):
    argv, fragments = ERROR_CASES[case]
    argv = [a.format(**bad_files) for a in argv]
    code, out, err = run_cli(*argv)
    assert_user_error(code, err, *fragments)
    assert out == ""
    assert not (bad_files["tmp"] / "f.png").exists()


# -- the real console script --------------------------------------------------------
def _run_script(*argv, cwd):
    env = dict(os.environ, PYTHONWARNINGS="ignore")
    return subprocess.run(_console_script() + list(argv), capture_output=True, text=True,
                          cwd=cwd, env=env, timeout=300)


def test_console_script_simulate_json(tmp_path):
    proc = _run_script("simulate", "--duration", "60", "--json", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    d = json.loads(proc.stdout)
    assert d["status"] == "ok" and d["impacts"]
    assert IMPACT_KEYS <= set(d["impacts"][0])


@pytest.mark.parametrize("argv, fragment", [
    (["simulate", "--duration", "10", "--torque", "abc"], "--torque"),
    (["simulate", "--duration", "10", "--bell", "{unknown_key}"], "unknown key"),
])
def test_console_script_user_error_has_no_traceback(bad_files, argv, fragment):
    argv = [a.format(**bad_files) for a in argv]
    proc = _run_script(*argv, cwd=bad_files["tmp"])
    assert_user_error(proc.returncode, proc.stderr, fragment)
    assert proc.stdout == ""


def test_incomplete_simulation_exits_1_but_writes_output(run_cli, monkeypatch):
    """A run that stops early (here: a forced event-rate limit) still prints its JSON, exit 1."""
    sim_mod = sys.modules["bellopt.sim.simulator"]
    real = sim_mod.simulate

    def strict(*a, **kw):
        kw["options"] = bellopt.SimulationOptions(max_event_rate=3)
        return real(*a, **kw)

    monkeypatch.setattr(sim_mod, "simulate", strict)
    code, out, err = run_cli("simulate", "--duration", "100", "--json")
    assert code == 1
    d = json.loads(out)
    assert d["status"] == "event_rate_exceeded" and d["t"] < 100
    assert err.startswith("bellopt: warning: the simulation stopped early")


def test_compile_command_reports_each_part(run_cli):
    """``bellopt compile`` (the quick start's install step) compiles or loads every kernel
    and says which; the session's conftest compiled them, so here they load."""
    code, out, err = run_cli("compile")
    assert code == 0
    assert "compiled kernels ready" in out
    assert "the simulator is in the cache" in err
    for part in ("simulator", "classifier", "loads"):
        assert f"  {part}: " in err
    code, out, err = run_cli("compile", "--quiet")
    assert code == 0 and out == "" and err == ""


_SIGNATURES = """
import json, sys
from numba.core.registry import CPUDispatcher
from bellopt.cli.compile import compile_kernels

def signatures():
    return {f"{m}.{k}": sorted(map(str, v.signatures))
            for m, mod in list(sys.modules.items()) if m.startswith("bellopt")
            for k, v in vars(mod).items() if isinstance(v, CPUDispatcher) and v.__module__ == m}

compile_kernels()
before = signatures()
from bellopt import classify, simulate
from bellopt.loads import loads
r = simulate(t_end=600.0)
classify(r)
classify(r, judge="perceived")
loads(r)
loads(simulate(t_end=60.0, sample_rate=100.0))
after = signatures()
print(json.dumps({k: v for k, v in after.items() if v != before.get(k, [])}))
"""


def test_compile_covers_what_commands_run():
    """The classifier's and the loads' parts of ``bellopt compile`` run on a made-up run
    (so they compile apart from the simulator): a real run's classification and loads
    afterwards need no kernel signature they did not already produce."""
    p = subprocess.run([sys.executable, "-c", _SIGNATURES], capture_output=True, text=True,
                       timeout=600, cwd=Path(__file__).resolve().parents[2])
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout) == {}


@pytest.mark.parametrize("preset", [None, "3"])
def test_the_program_runs_one_blas_thread_unless_told(preset):
    """The bellopt program sets OPENBLAS_NUM_THREADS (and MKL's) to 1 before numpy loads,
    where the environment leaves them unset; a library import leaves them alone."""
    script = ("import sys, os; sys.argv[0] = sys.argv[1]; import bellopt, numpy; "
              "print(os.environ.get('OPENBLAS_NUM_THREADS'), os.environ.get('MKL_NUM_THREADS'))")
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS",
                                                          "MKL_NUM_THREADS")}
    if preset is not None:
        env["OPENBLAS_NUM_THREADS"] = preset
    got = {}
    for argv0 in ("bellopt", "a_script.py"):
        out = subprocess.run([sys.executable, "-c", script, argv0], capture_output=True,
                             text=True, env=env, check=True).stdout.split()
        got[argv0] = out
    assert got["bellopt"] == [preset or "1", "1"]
    assert got["a_script.py"] == [preset or "None", "None"]
