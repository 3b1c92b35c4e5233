"""Faults: signals at random moments, read-only folders, full disks, umask, replays as printed.

Every command runs in a subprocess (``python -m bellopt``), as a user would
run it. An interrupted run must exit ``128 + signal`` within
:data:`STOP_LIMIT` seconds of the signal, print one line (no traceback), leave
no temporary file, and a re-run must give the same results as an
uninterrupted run. The default run interrupts each command a few times; the
``slow`` sweep :data:`SWEEP` times at moments drawn from a seeded generator.
"""
from __future__ import annotations

import json
import os
import random
import resource
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
#: Seconds from the signal to the process's exit.
STOP_LIMIT = 2.0
#: A run that exits 0 this soon after the signal, with nothing on stderr, was ending as it
#: came (the signal raced its exit); its outputs must then be whole.
FINISHING = 0.5
#: Interrupts per command in the slow sweep.
SWEEP = 10

#: One design of the 150 kg catalogue bell: every stage of ``solve`` in about 40 s (the
#: reference bell's launch search and margins take 60 s).
SMALL_PROBLEM = f"""
name = "small"
description = "fault tests"
[bell]
file = {json.dumps(str(ROOT / "problems" / "bells" / "bell_150kg.toml"))}
[design]
lr = 0.02
torque = 14.0
[target]
schemes = ["falling_2"]
[objective]
minimise = "launch_time"
candidates = 1
[uncertainty]
plants = 2
[outputs]
optimise_launch = true
figures = false
settled_at = 900.0
"""

#: Small runs of each long command: argv (``{d}`` the output folder, ``{ctl}`` a
#: controller file) and the output files whose bytes must be reproduced.
COMMANDS = {
    "optimize": (["optimize", "--no-robustness", "--passes", "20", "--out", "{d}"],
                 ["schedule.csv"]),
    "compare-launch": (["compare-launch", "--passes", "20", "--plants", "2", "--out", "{d}"],
                       ["comparison.csv", "schedule.csv"]),
    "solve": (["solve", "{problem}", "--results", "{d}", "--workers", "2"],
              ["small/design_table.csv"]),
    "diagram": (["diagram", "--lr", "-0.1", "0.1", "0.02", "--torque", "200", "300", "12.5",
                 "--workers", "2", "--chunk-size", "2", "--out", "{d}"], ["diagram.csv"]),
    "continue": (["continue", "--to", "260", "--no-check", "--out", "{d}"], ["branch.csv"]),
    # the closed loop decides under a wall-clock budget (ControllerSettings.budget), so two
    # uninterrupted runs on a loaded machine may differ: its re-run is checked whole, not equal
    "launch": (["launch", "{ctl}", "--torque-gain", "0.95", "--duration", "600", "--out", "{d}"],
               []),
}


def _env(**extra):
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    env.pop("COLUMNS", None)
    env.update(extra)
    return env


def _argv(name, d, fixtures):
    argv, files = COMMANDS[name]
    return [a.format(d=d, **fixtures) for a in argv], files


def run(argv, *, cwd, preexec_fn=None, timeout=900):
    """Run ``bellopt ARGV``; ``(returncode, stdout, stderr)``."""
    p = subprocess.run([sys.executable, "-m", "bellopt", *argv], cwd=cwd, env=_env(),
                       capture_output=True, text=True, timeout=timeout, preexec_fn=preexec_fn)
    return p.returncode, p.stdout, p.stderr


def interrupt(argv, *, cwd, after: float, sig=signal.SIGINT):
    """Start ``bellopt ARGV``, send ``sig`` after ``after`` s; ``(code, stderr, stop time)``.

    The stop time is None when the run ended before the signal.
    """
    p = subprocess.Popen([sys.executable, "-m", "bellopt", *argv], cwd=cwd, env=_env(),
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        p.wait(after)
        out, err = p.communicate()
        return p.returncode, err, None
    except subprocess.TimeoutExpired:
        pass
    t0 = time.perf_counter()
    p.send_signal(sig)
    try:
        out, err = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
    return p.returncode, err, time.perf_counter() - t0


def _no_temporaries(d: Path):
    left = [str(f) for f in Path(d).rglob("*") if f.name.endswith(".tmp") or ".tmp-" in f.name]
    assert not left, left


def assert_interrupted(code, err, stop, sig=signal.SIGINT):
    if stop is None:  # finished before the signal: a normal run
        assert code in (0, 1), err
        return
    assert code == 128 + sig, (code, err)
    assert stop <= STOP_LIMIT, f"stopped {stop:.2f} s after the signal"
    assert "Traceback" not in err, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    name = "SIGINT" if sig == signal.SIGINT else "SIGTERM"
    assert lines[0].startswith(f"bellopt: interrupted ({name}): "), err
    assert "to run it again: bellopt " in lines[0]


@pytest.fixture(scope="module")
def fixtures(tmp_path_factory):
    """The small problem file and a controller (from one closed-loop optimisation)."""
    d = tmp_path_factory.mktemp("faults")
    (d / "small.toml").write_text(SMALL_PROBLEM)
    code, out, err = run(["optimize", "--closed-loop", "--no-robustness", "--passes", "20",
                          "--out", str(d / "ctl")], cwd=d)
    assert code == 0, err
    return {"problem": str(d / "small.toml"), "ctl": str(d / "ctl" / "controller.json"),
            "_dir": d, "_optimize_stdout": out}


_REFERENCE = {}


def reference(name, fixtures):
    """The output files of an uninterrupted run, and its wall time."""
    if name not in _REFERENCE:
        d = fixtures["_dir"] / f"ref-{name}"
        argv, files = _argv(name, d, fixtures)
        t0 = time.perf_counter()
        code, _, err = run(argv, cwd=fixtures["_dir"])
        assert code == 0, err
        _REFERENCE[name] = ({f: (d / f).read_bytes() for f in files}, time.perf_counter() - t0)
    return _REFERENCE[name]


def _interrupt_and_rerun(name, fixtures, moments, sig=signal.SIGINT):
    want, _ = reference(name, fixtures)
    for i, after in enumerate(moments):
        d = fixtures["_dir"] / f"{name}-{sig}-{i}"
        argv, files = _argv(name, d, fixtures)
        code, err, stop = interrupt(argv, cwd=fixtures["_dir"], after=after, sig=sig)
        if code == 0 and stop is not None and stop <= FINISHING and not err.strip():
            # the signal came as the run was ending (its work done): it must be whole
            assert {f: (d / f).read_bytes() for f in files} == want, name
            stop = None
        assert_interrupted(code, err, stop, sig)
        if d.exists():
            _no_temporaries(d)
        code, _, err = run(argv, cwd=fixtures["_dir"])  # resumes or starts again
        assert code == 0 or (name == "launch" and code == 1), err
        got = {f: (d / f).read_bytes() for f in files}
        assert got == want, f"{name}: interrupted at {after:.2f} s, re-run differs"
        if name == "launch":
            rep = json.loads((d / "report.json").read_text())
            assert rep["status"] in ("ok", "not_reached", "failed") and (d / "launch.png").exists()
            lines = (d / "schedule.csv").read_text().splitlines()
            assert lines[0] == "t_start,t_end,amplitude" and len(lines) == len(rep["schedule"]) + 1


def _moments(name, fixtures, n, seed):
    _, wall = reference(name, fixtures)
    rng = random.Random(f"{name}-{seed}")
    return [rng.uniform(0.5, max(1.0, wall)) for _ in range(n)]


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow) if n == "solve" else n
                                  for n in COMMANDS])
def test_sigint_at_a_random_moment(name, fixtures):
    _interrupt_and_rerun(name, fixtures, _moments(name, fixtures, 1, 0))


# SIGTERM takes the path of SIGINT with another code: one command by default
@pytest.mark.parametrize("name", [pytest.param("optimize", marks=pytest.mark.slow), "diagram"])
def test_sigterm(name, fixtures):
    _interrupt_and_rerun(name, fixtures, _moments(name, fixtures, 1, 1), sig=signal.SIGTERM)


@pytest.mark.slow
@pytest.mark.parametrize("name", list(COMMANDS))
def test_sigint_sweep(name, fixtures):
    _interrupt_and_rerun(name, fixtures, _moments(name, fixtures, SWEEP, 2))


def test_ipopt_interrupt_is_not_a_failed_attempt(fixtures):
    """SIGINT inside an IPOPT solve stops the solve and the command: no result is written."""
    d = fixtures["_dir"] / "ipopt-int"
    argv, _ = _argv("optimize", d, fixtures)
    code, err, stop = _interrupt_in_ipopt(argv, cwd=fixtures["_dir"])
    assert stop is not None, "the run ended before its IPOPT solve was seen"
    assert code == 130, (code, err)
    assert stop <= STOP_LIMIT, f"stopped {stop:.2f} s after the signal"
    assert "Traceback" not in err, err
    assert err.count("bellopt: interrupted") == 1, err
    assert err.rstrip().rsplit("bellopt: interrupted (SIGINT): ", 1)[-1].count("\n") == 0, err
    assert not (d / "report.json").exists() and not (d / "schedule.csv").exists()


def _interrupt_in_ipopt(argv, *, cwd, timeout: float = 300.0):
    """Run ``bellopt ARGV`` with its stderr on a pseudo-terminal, so it shows its progress
    bars; send SIGINT once the bar of an IPOPT solve is drawn (watched for, not guessed
    from a reference run's wall time, which a loaded machine stretches).
    ``(code, stderr, stop time)``; the stop time is None if no solve was seen."""
    import fcntl
    import pty
    import select
    import struct
    import termios

    master, slave = pty.openpty()
    # a new pseudo-terminal reports 0 rows, where tqdm hides its bars
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 160, 0, 0))
    p = subprocess.Popen([sys.executable, "-m", "bellopt", *argv], cwd=cwd, env=_env(),
                         stdout=subprocess.DEVNULL, stderr=slave)
    os.close(slave)
    buf, t0 = b"", None
    deadline = time.monotonic() + timeout
    try:
        while time.monotonic() < deadline:
            if t0 is None and b"IPOPT solve" in buf:
                t0 = time.perf_counter()
                p.send_signal(signal.SIGINT)
            if not select.select([master], [], [], 0.2)[0]:
                if p.poll() is not None:
                    break
                continue
            try:
                chunk = os.read(master, 65536)
            except OSError:  # EIO: every writer closed it
                break
            if not chunk:
                break
            buf += chunk
        p.wait(60)
    finally:
        if p.poll() is None:
            p.kill()
        os.close(master)
    stop = None if t0 is None else time.perf_counter() - t0
    return p.returncode, buf.decode(errors="replace"), stop


def test_solve_interrupted_in_its_launch_stage_caches_nothing_of_it(fixtures):
    """The interrupted launch optimisation is not in cache.json; the re-run computes it."""
    d = fixtures["_dir"] / "solve-launch"
    argv, files = _argv("solve", d, fixtures)
    cache = d / "small" / "cache.json"
    p = subprocess.Popen([sys.executable, "-m", "bellopt", *argv], cwd=fixtures["_dir"],
                         env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        # cache.json holds the sweeps and the quadratic launch before the launch stage starts
        deadline = time.time() + 600
        while time.time() < deadline and p.poll() is None:
            if cache.exists() and len(json.loads(cache.read_text() or "{}")) >= 2:
                break
            time.sleep(0.2)
        before = json.loads(cache.read_text())
        time.sleep(1.0)
        t0 = time.perf_counter()
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
    assert_interrupted(p.returncode, err, time.perf_counter() - t0)
    after = json.loads(cache.read_text())
    assert set(after) == set(before), "an interrupted stage was cached"
    code, _, err = run(argv, cwd=fixtures["_dir"])
    assert code == 0, err
    want, _ = reference("solve", fixtures)
    assert {f: (d / f).read_bytes() for f in files} == want


# -- writes ----------------------------------------------------------------
def _fsize(limit):
    def set_limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return set_limit


#: Commands that write, at a small size: argv with ``{d}`` the output folder.
WRITERS = {
    "simulate": ["simulate", "--duration", "300", "--events", "{d}/events.csv"],
    "plot-motion": ["plot-motion", "--at", "60", "--out", "{d}/motion.png"],
    "diagram": ["diagram", "--judge", "perceived", "--lr", "-0.1", "0.1", "0.05", "--torque",
                "200", "300", "50", "--workers", "1", "--out", "{d}"],
    "diagram-1d": ["diagram-1d", "--lr", "-0.1", "0.1", "0.05", "--torque", "229.6",
                   "--judge", "perceived", "--workers", "1", "--out", "{d}"],
    "continue": ["continue", "--to", "240", "--no-check", "--out", "{d}"],
}
SLOW_WRITERS = {
    "optimize": COMMANDS["optimize"][0],
    "compare-launch": COMMANDS["compare-launch"][0],
    "solve": ["solve", "{problem}", "--results", "{d}", "--workers", "1"],
    "launch": COMMANDS["launch"][0],
}

_OLD = b"earlier result\n"


def _seed_old(d: Path) -> Path:
    d.mkdir(parents=True, exist_ok=True)
    old = d / "earlier.txt"
    old.write_bytes(_OLD)
    return old


def _full_disk(name, argv_t, fixtures):
    d = fixtures["_dir"] / f"full-{name}"
    old = _seed_old(d)
    argv = [a.format(d=d, **fixtures) for a in argv_t]
    code, out, err = run(argv, cwd=fixtures["_dir"], preexec_fn=_fsize(2000))
    assert code == 2, (code, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("bellopt: error: cannot write "), err
    assert str(d) in lines[0], err
    assert "Traceback" not in err
    assert old.read_bytes() == _OLD
    _no_temporaries(d)


@pytest.mark.parametrize("name", list(WRITERS))
def test_full_disk(name, fixtures):
    _full_disk(name, WRITERS[name], fixtures)


@pytest.mark.slow
@pytest.mark.parametrize("name", list(SLOW_WRITERS))
def test_full_disk_long_commands(name, fixtures):
    _full_disk(name, SLOW_WRITERS[name], fixtures)


def _read_only(d: Path, on: bool) -> None:
    """Make the folder ``d`` read-only (or writable again). Root writes into a 0555 folder,
    so as root the folder is also made immutable (``chattr +i``: not even root may add,
    rename or remove its entries); where that is not allowed the test is skipped."""
    if not on and os.geteuid() == 0:
        subprocess.run(["chattr", "-i", str(d)], capture_output=True, check=True)
    os.chmod(d, 0o555 if on else 0o755)
    if on and os.geteuid() == 0:
        r = subprocess.run(["chattr", "+i", str(d)], capture_output=True)
        if r.returncode != 0:
            os.chmod(d, 0o755)
            pytest.skip(f"running as root and chattr +i is refused here: {r.stderr!r}")


@pytest.mark.parametrize("name", list(WRITERS) + list(SLOW_WRITERS))
def test_read_only_folder_refused_before_any_work(name, fixtures):
    d = fixtures["_dir"] / f"ro-{name}"
    old = _seed_old(d)
    folders = [d]
    if name == "solve":
        (d / "small").mkdir()
        folders.insert(0, d / "small")
    done = []
    try:
        for f in folders:
            _read_only(f, True)
            done.append(f)
        argv_t = {**WRITERS, **SLOW_WRITERS}[name]
        argv = [a.format(d=d, **fixtures) for a in argv_t]
        t0 = time.perf_counter()
        code, _, err = run(argv, cwd=fixtures["_dir"])
        wall = time.perf_counter() - t0
    finally:
        for f in done:
            _read_only(f, False)
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("bellopt: error: ") and str(d) in lines[0]
    assert old.read_bytes() == _OLD
    assert wall < 60  # refused up front, not after the computation


def test_umask_022_gives_0644(fixtures):
    d = fixtures["_dir"] / "umask"
    argv = [a.format(d=d) for a in WRITERS["diagram"]]

    def umask():
        os.umask(0o022)

    code, _, err = run(argv, cwd=fixtures["_dir"], preexec_fn=umask)
    assert code == 0, err
    files = [f for f in d.rglob("*") if f.is_file()]
    assert {f.name for f in files} >= {"diagram.csv", "diagram.json", "diagram.png",
                                       "diagram.units.json"}
    modes = {f.name: oct(f.stat().st_mode & 0o777) for f in files}
    assert set(modes.values()) == {"0o644"}, modes


def test_outputs_state_units(fixtures):
    d = fixtures["_dir"] / "umask"
    if not (d / "diagram.csv").exists():
        test_umask_022_gives_0644(fixtures)
    units = json.loads((d / "diagram.units.json").read_text())["units"]
    assert units["lr"] == "m" and units["torque"] == "N m" and units["transient_time"] == "s"
    meta = json.loads((d / "diagram.json").read_text())
    assert meta["units"]["at"] == "s"
    # ten significant digits at most in the table
    import csv

    with open(d / "diagram.csv") as fh:
        for row in csv.DictReader(fh):
            for k, v in row.items():
                if v and v[0].isdigit() and "." in v and "e" not in v:
                    assert len(v.replace(".", "").lstrip("0")) <= 10, (k, v)


def test_huge_duration_refused_up_front(fixtures):
    t0 = time.perf_counter()
    code, _, err = run(["simulate", "--duration", "1e9"], cwd=fixtures["_dir"])
    assert code == 2 and "GB" in err and "--max-memory" in err, err
    assert time.perf_counter() - t0 < 60


@pytest.mark.parametrize("argv", [
    ["plot-motion", "--at", "100", "--sample-rate", "1e7", "--out", "{d}/m.png"],
    ["loads", "--at", "2400", "--sample-rate", "1e5", "--out", "{d}/loads"],
    ["loads", "--at", "1e9", "--out", "{d}/loads"],
    ["launch", str(ROOT / "results" / "double_kiss_zone_switch" / "launches"
                   / "lr+0.150_T275_zone_switch.json"), "--duration", "1e9", "--out", "{d}/zs"]],
    ids=["plot-motion", "loads", "loads-at", "launch-zone-switch"])
def test_samples_beyond_the_memory_refused_up_front(argv, fixtures):
    """Uniform samples are held whole (plot-motion: 20 s at 10 MHz, 50 GB; loads: 2400 s at
    100 kHz, 48 GB), and so is the event log (loads and the zone-switch launch did not check
    it): refused before any work, with one line naming the options, where the run used to
    be killed by the kernel's out-of-memory killer (exit 137) or to run for days."""
    d = fixtures["_dir"] / "memory"
    t0 = time.perf_counter()
    code, _, err = run([a.format(d=d) for a in argv], cwd=fixtures["_dir"])
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and "GB" in err and "--max-memory" in err, err
    assert time.perf_counter() - t0 < 60 and not d.exists()


def test_samples_within_the_memory_still_run(fixtures, tmp_path):
    """The estimate is not a blanket refusal: a fine but affordable sampling still runs."""
    code, _, err = run(["loads", "--at", "60", "--sample-rate", "2000", "--out",
                        str(tmp_path / "loads")], cwd=fixtures["_dir"])
    assert code == 0, err
    assert (tmp_path / "loads" / "loads.csv").stat().st_size > 60 * 2000 * 10


# -- replays as printed ----------------------------------------------------
def _printed(stdout, prefix):
    line = next(ln for ln in stdout.splitlines() if ln.startswith(prefix))
    return line[len(prefix):]


def test_optimize_replay_runs_as_printed(fixtures):
    out = fixtures["_optimize_stdout"]
    cmd = _printed(out, "replay: ")
    cmd, claim = cmd.split("  (settled: ")
    argv = shlex.split(cmd)
    assert argv[0] == "bellopt" and "--launch" in argv and "--torque" in argv
    code, got, err = run(argv[1:], cwd=fixtures["_dir"])
    assert code == 0, err
    assert got.split()[0] == claim.rstrip(")")


def test_launch_replay_runs_as_printed(fixtures):
    d = fixtures["_dir"] / "replay-launch"
    argv, _ = _argv("launch", d, fixtures)
    code, out, err = run(argv, cwd=fixtures["_dir"])
    assert code in (0, 1), err
    assert _printed(out, "plant: ").endswith("torque gain 0.95")
    assert "learnt parameters (assumed -> learnt, true): " in out
    rep = json.loads((d / "report.json").read_text())
    assert rep["parameters"]["torque_gain"]["true"] == 0.95
    cmd = shlex.split(_printed(out, "replay: "))
    assert cmd[0] == "bellopt" and "--bell" in cmd
    code, got, err = run(cmd[1:] + ["--json"], cwd=fixtures["_dir"])
    assert code == 0, err
    sim = json.loads(got)
    assert len([i for i in sim["impacts"] if i["kind"] == "impact"]) == rep["impacts"]


_EARLY_CHILD = """
import os, signal, sys, time
from bellopt import _interrupt, _startup
signal.signal(signal.SIGINT, _startup._stop)  # as in the bellopt program, before its command

def run():  # the signal reaches the child before its command installs its own handlers
    os.kill(os.getpid(), signal.SIGINT)
    time.sleep(10)
    return 0

sys.exit(_interrupt.supervise(run, interrupted_line=lambda exc: "the parent's line"))
"""


def test_a_child_stopped_while_starting_is_reported_once():
    p = subprocess.run([sys.executable, "-c", _EARLY_CHILD], env=_env(), capture_output=True,
                       text=True, timeout=60)
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 130, p.stderr
    assert len(lines) == 1 and lines[0].startswith("bellopt: interrupted (SIGINT): nothing was "
                                                   "written (stopped while starting)"), p.stderr


def test_a_signal_inside_the_compiler_is_recorded_not_raised():
    """numba compiles through llvmlite's ctypes callbacks, which swallow an exception and
    leave the process broken (a segfault): there the handler only records the signal (the
    supervising parent stops the process after its grace period)."""
    from bellopt import _interrupt

    scope = {}
    exec(compile("import sys\nframe = sys._getframe()\n", "/site/numba/core/fake.py", "exec"),
         scope)
    before = (_interrupt._state.signum, _interrupt._state.raised, _interrupt._state.quiet)
    try:
        _interrupt._state.signum, _interrupt._state.raised = None, None
        _interrupt._raising_handler(signal.SIGINT, scope["frame"])  # must not raise
        assert _interrupt._state.signum == signal.SIGINT
        with pytest.raises(_interrupt.Interrupted):
            _interrupt._raising_handler(signal.SIGINT, sys._getframe())
    finally:
        _interrupt._state.signum, _interrupt._state.raised, _interrupt._state.quiet = before


def test_a_signal_kept_by_the_compiler_is_raised_once_it_returns():
    """A signal that comes while numba compiles is kept (above); once the compiler returns
    it is raised within a fraction of a second, so a compilation that ends within the
    parent's grace period no longer lets the command run on to its end."""
    from bellopt import _interrupt

    scope = {}
    exec(compile("import os, signal, time\n"
                 "def compiling(seconds):\n"
                 "    os.kill(os.getpid(), signal.SIGINT)\n"
                 "    end = time.perf_counter() + seconds\n"
                 "    while time.perf_counter() < end:\n"
                 "        pass\n", "/site/numba/core/fake.py", "exec"), scope)
    with _interrupt.handling():
        scope["compiling"](0.3)  # the signal comes inside: kept, not raised there
        assert _interrupt.pending() == signal.SIGINT
        t0 = time.perf_counter()
        with pytest.raises(_interrupt.Interrupted):
            while time.perf_counter() < t0 + 5.0:  # the command's own work after compiling
                pass
        assert time.perf_counter() - t0 < 0.5
    assert signal.getsignal(signal.SIGALRM) == signal.SIG_DFL  # handling() put it back


_SIGNAL_AT_FORK = []


def _signal_after_fork():
    if _SIGNAL_AT_FORK:
        _SIGNAL_AT_FORK.clear()
        os.kill(os.getpid(), signal.SIGINT)


def test_a_signal_while_the_workers_are_forked_stops_the_run():
    """A signal that comes during a fork is raised inside the at-fork hooks, which print
    "Exception ignored" and let the run go on: the pool forks its workers with the signal
    held, so it stops the run (here the signal is sent from an after-fork hook)."""
    from bellopt import _interrupt
    from bellopt._parallel import local_executor

    if not hasattr(os, "register_at_fork"):
        pytest.skip("no fork here")
    os.register_at_fork(after_in_parent=_signal_after_fork)  # idle unless the flag is set
    with _interrupt.handling():
        _SIGNAL_AT_FORK.append(True)
        with pytest.raises(_interrupt.Interrupted):
            ex = local_executor(2)
            ex.submit(int).result()  # without the held signal, the fork would be here
            ex.shutdown()
    assert not _SIGNAL_AT_FORK


def _main_running(monkeypatch, func, command: str) -> int:
    """``bellopt COMMAND`` through the program's own ``_main`` with ``func`` as the
    command's body (its handlers, its exit code, its one interrupted line)."""
    import argparse
    import types

    import bellopt.cli as cli

    class P(argparse.ArgumentParser):
        def parse_args(self, argv=None, namespace=None):
            return types.SimpleNamespace(func=func, quiet=True)

    monkeypatch.setattr(cli, "build_parser", lambda: P())
    return cli._main([command])


def _assert_one_interrupted_line(capsys) -> None:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("bellopt: interrupted (SIGINT)"), err


def test_an_interrupt_that_cut_an_extension_import_short_is_reported_as_one(monkeypatch,
                                                                             capsys):
    """A SIGINT handled while a C extension initialises (matplotlib's _image) leaves an
    ImportError that need not carry the interrupt: the command still ends as interrupted,
    with one line and 130, not a traceback and 1."""
    from bellopt import _interrupt

    def func(args):
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(2)
        except _interrupt.Interrupted:
            pass
        raise ImportError("initialization failed")

    assert _main_running(monkeypatch, func, "diagram") == 130
    _assert_one_interrupted_line(capsys)


def test_an_error_without_an_interrupt_behind_it_is_not_taken_for_one(monkeypatch):
    """A fault of the program that no signal caused keeps its traceback (it is a bug to
    report, not an interrupt)."""
    def func(args):
        raise ValueError("a bug")

    with pytest.raises(ValueError, match="a bug"):
        _main_running(monkeypatch, func, "diagram")


@pytest.mark.parametrize("wrapper", [RuntimeError, SystemError, ImportError, ValueError])
def test_an_interrupt_wrapped_by_python_is_reported_as_one(monkeypatch, capsys, wrapper):
    """A signal raised where Python wraps the exception (a class built during an import:
    RuntimeError from __set_name__; a C callback: SystemError; an extension's
    initialisation: ImportError; any other error a library makes of it) is still an
    interrupt."""
    from bellopt import _interrupt

    def func(args):
        try:
            raise _interrupt.Interrupted(signal.SIGINT)
        except _interrupt.Interrupted as exc:
            raise wrapper("Error calling __set_name__") from exc

    assert _main_running(monkeypatch, func, "compare-launch") == 130
    _assert_one_interrupted_line(capsys)


def test_an_interrupt_taken_for_a_failed_step_still_stops_the_command(monkeypatch, capsys):
    """CasADi turns an exception raised inside one of its calls (the handler's Interrupted)
    into an ordinary error, which a caller may take for a failed step and go on: the
    command must still end as interrupted, with one line, not exit 0."""
    def func(args):
        try:
            try:
                os.kill(os.getpid(), signal.SIGINT)  # the handler raises here
                time.sleep(2.0)
            except KeyboardInterrupt:
                raise RuntimeError("Error in Function::call for 'F'") from None
        except RuntimeError:
            pass  # a failed step: the caller goes on and finishes
        return 0

    assert _main_running(monkeypatch, func, "continue") == 130
    _assert_one_interrupted_line(capsys)


def test_a_signal_while_starting_stops_the_run_even_where_it_was_ignored(tmp_path):
    """A process started with SIGINT ignored (a background job of a script; a test runner's
    worker) used to ignore it only until the command's handlers came: a signal sent while
    it started was lost and the run went on to its end with exit 0."""
    p = subprocess.Popen([sys.executable, "-m", "bellopt", "continue", "--to", "260",
                          "--no-check", "--out", str(tmp_path / "c")], cwd=tmp_path, env=_env(),
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    time.sleep(0.3)  # still importing
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 130, err
    assert err.strip().startswith("bellopt: interrupted (SIGINT)"), err


class _SignalledWhileCollected:
    """An object whose finalizer gets the signal: the handler runs inside ``__del__``, where
    Python ignores what is raised (as in a weakref callback during garbage collection)."""

    def __del__(self):
        os.kill(os.getpid(), signal.SIGINT)
        for _ in range(10000):  # the handler runs here, at a bytecode boundary
            pass


def test_a_signal_inside_a_finalizer_stops_the_command_without_a_traceback(monkeypatch,
                                                                           capsys):
    """Python swallows an exception raised inside a finalizer or a weakref callback and
    prints "Exception ignored in ... Traceback": the handler's Interrupted raised there must
    neither print that nor be lost; it is raised again once ordinary code runs, so the command
    stops soon (not at its end) with its one line."""
    ran, printed = [], []
    monkeypatch.setattr(sys, "unraisablehook", printed.append)  # what Python would print

    def func(args):
        obj = _SignalledWhileCollected()
        del obj  # collected now: the signal comes inside __del__
        t0 = time.perf_counter()
        while time.perf_counter() < t0 + 5.0:  # the command's work after the collection
            pass
        ran.append("to its end")
        return 0

    assert _main_running(monkeypatch, func, "compare-launch") == 130
    assert not ran and not printed, printed
    _assert_one_interrupted_line(capsys)


_PARQUET_ON_A_FULL_DISK = """
import resource, signal, sys
import pandas as pd
from bellopt._io import write_parquet
from bellopt.cli._common import write_error
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit fails with EFBIG
resource.setrlimit(resource.RLIMIT_FSIZE, (2000, 2000))
try:
    write_parquet(sys.argv[1], pd.DataFrame({"x": range(5000)}))
except OSError as exc:
    print(write_error(exc))
"""


def test_a_parquet_table_on_a_full_disk_names_its_file_and_leaves_none(tmp_path):
    """pyarrow wrote the table to its file directly: a full disk left a part-written file
    and an error naming no file ('cannot write an output file')."""
    dest = tmp_path / "diagram.parquet"
    p = subprocess.run([sys.executable, "-c", _PARQUET_ON_A_FULL_DISK, str(dest)], env=_env(),
                       capture_output=True, text=True, timeout=120)
    assert p.stdout.strip().startswith(f"cannot write {dest} "), (p.stdout, p.stderr)
    assert not dest.exists() and list(tmp_path.iterdir()) == []


_REAPED_AS_SIGNALLED = """
import os, signal, sys
from bellopt import _interrupt

pid = os.fork()
if pid == 0:
    os._exit(0)
real = os.waitpid
calls = []

def waitpid(p, options):
    # the child exits and is reaped just as the signal comes: the handler's exception is
    # raised before the status is kept
    calls.append(options)
    if len(calls) == 1:
        res = real(p, options)
        signal.raise_signal(signal.SIGINT)
        return res
    return real(p, options)

os.waitpid = waitpid
sys.exit(_interrupt._parent(pid, lambda exc: "the parent's line", 1.0, [0]))
"""


def test_a_child_reaped_as_the_signal_comes_still_ends_as_interrupted():
    p = subprocess.run([sys.executable, "-c", _REAPED_AS_SIGNALLED], env=_env(),
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 130, p.stderr
    assert p.stderr.strip().splitlines() == ["the parent's line"], p.stderr
