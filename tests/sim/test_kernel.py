"""The compiled kernel's structure: recorded passages leave the motion unchanged, one motor zone."""
import os
import subprocess
import sys

import numpy as np
import pytest
from conftest import CELLS_SCRIPT

import bellopt
from bellopt.params import PARAM_ORDER
from bellopt.sim import _hybrid
from bellopt.sim.events import EVENT_KINDS, TRANSITIONS
from bellopt.sim.model import MOTOR_ZONE
from bellopt.sim.simulator import Simulator

_RECORDED = [k for k, tr in enumerate(TRANSITIONS) if tr.recorded_only]


def _dynamics(events):
    keep = ~np.isin(events.kind, _RECORDED)
    return (events.t[keep], events.kind[keep], events.x_before[keep], events.x_after[keep])


def test_motor_zone_index_is_the_model_s():
    assert _hybrid.ZI == PARAM_ORDER.index("motor_zone")
    assert bellopt.heart_of_lodz().vector(0.0)[_hybrid.ZI] == MOTOR_ZONE


def test_recording_passages_leaves_the_motion_bit_for_bit():
    lean = bellopt.SimulationOptions(record_turns=False, record_zero_passages=False)
    a = bellopt.simulate(lr=-0.3, torque=400.0, t_end=300.0, options=lean)
    b = bellopt.simulate(lr=-0.3, torque=400.0, t_end=300.0)
    assert b.events.count("clapper_turn") > 100 and b.events.count("clapper_zero") > 100
    for u, v in zip(_dynamics(a.events), _dynamics(b.events)):
        assert np.array_equal(u, v)
    assert np.array_equal(a.x, b.x)
    assert a.stats["n_steps"] == b.stats["n_steps"]


def test_switching_recording_mid_run_leaves_the_motion_bit_for_bit():
    # Same stages (each advance ends on its t_end, which shapes the steps), always recording.
    plain = Simulator(lr=0.1, torque=300.0)
    for t in (70.0, 130.0, 200.0):
        plain.advance(t)
    sim = Simulator(lr=0.1, torque=300.0,
                    options=bellopt.SimulationOptions(record_turns=False,
                                                      record_zero_passages=False))
    sim.advance(70.0)
    sim.set_recording(turns=True, zero_passages=True)
    sim.advance(130.0)
    sim.set_recording(turns=False, zero_passages=True)
    sim.advance(200.0)
    for u, v in zip(_dynamics(plain.events), _dynamics(sim.events)):
        assert np.array_equal(u, v)
    assert np.array_equal(plain.x, sim.x)
    # The passages logged while recording are the plain run's, to the location tolerance.
    turns = EVENT_KINDS.index("bell_turn")
    mine = sim.events.window(70.0, 130.0)
    ref = plain.events.window(70.0, 130.0)
    assert np.array_equal(mine.t[mine.kind == turns], ref.t[ref.kind == turns])


def test_passages_are_logged_in_time_order_on_their_guards():
    res = bellopt.simulate(lr=0.13, torque=300.0, t_end=120.0)
    assert np.all(np.diff(res.events.t) >= 0.0)
    zero = res.events.select("clapper_zero")
    assert len(zero) > 50
    assert np.max(np.abs(zero.x_before[:, 1])) < 1e-9


def _compiled_and_cached_agree(tmp_path, compiled_run):
    runs, env = [], dict(os.environ)
    if compiled_run is not None:
        runs.append(np.load(compiled_run))
        names = ("cached",)
    else:
        env["NUMBA_CACHE_DIR"] = str(tmp_path / "cache")
        names = ("compiled", "cached")
    for name in names:
        out = tmp_path / f"{name}.npz"
        subprocess.run([sys.executable, "-c", CELLS_SCRIPT, str(out)], env=env, check=True,
                       timeout=900)
        runs.append(np.load(out))
    if compiled_run is None:
        assert len(list((tmp_path / "cache").rglob("*.nbc"))) > 5  # the second run had a cache
    for key in runs[0].files:
        assert np.array_equal(runs[0][key], runs[1][key]), key


def test_compiled_and_cached_kernels_agree(tmp_path, compiled_run):
    """A process that compiles the kernel and one that loads it from numba's cache give
    the same events bit for bit (fused multiply-adds must not depend on inlining across
    compiled functions: bellopt/sim/_jit.py). Both run chaotic-enough cells for 1200 s,
    where a last-bit difference shows.

    The compiling process is the one that compiled the package's kernel for this test
    session (a fresh install, as in CI); a process loading the package's cache is run
    here. On a warm cache there is no such process: the test with a compile of its own is
    ``test_compiled_and_cached_kernels_agree_on_a_fresh_cache`` (slow)."""
    if compiled_run is None:
        pytest.skip("the kernel was cached when the session started; the same check with a "
                    "compile of its own (about 3 min) runs with -m slow")
    _compiled_and_cached_agree(tmp_path, compiled_run)


@pytest.mark.slow
def test_compiled_and_cached_kernels_agree_on_a_fresh_cache(tmp_path):
    """As above, both processes here on a fresh cache of their own (one compile)."""
    _compiled_and_cached_agree(tmp_path, None)


def test_step_factor_is_err_to_the_minus_one_eighth():
    """The controller's factor 0.9 err**(-1/8), from err = a / sqrt(d), to 1e-5 over
    the norms a run meets; an infinite or NaN norm gives 0 (the smallest factor)."""
    from numba import njit

    from bellopt.sim._integrator import _step_factor

    factor = njit(lambda a, d: _step_factor(a, d))
    err = np.concatenate([10.0 ** np.linspace(-10, 6, 4001), [1.0, np.nextafter(1.0, 0.0), 2.0]])
    for d in (1e-30, 3.7, 1e40):
        got = np.array([factor(e * np.sqrt(d), d) for e in err])
        assert np.max(np.abs(got / (0.9 * err ** -0.125) - 1.0)) < 1e-5
    assert factor(np.inf, 1.0) == 0.0 and factor(np.nan, 1.0) == 0.0
