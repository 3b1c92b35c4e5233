"""Unit tests of the simulator API, schedules and the event log."""
import numpy as np
import pytest

from bellopt import (
    Constant,
    ParameterError,
    PiecewiseConstant,
    QuadraticLaunch,
    SimulationOptions,
    heart_of_lodz,
    simulate,
)
from bellopt.sim.events import EVENT_KINDS, TRANSITIONS
from bellopt.sim.model import MOTOR_ZONE
from bellopt.sim.simulator import Simulator


def test_staged_advance_equals_one_call():
    one = simulate(lr=0.1, torque=300.0, t_end=300.0)
    sim = Simulator(lr=0.1, torque=300.0)
    for t in (10.0, 55.5, 200.0, 300.0):
        assert sim.advance(t) == "ok"
    staged = sim.result()
    assert len(staged.events) == len(one.events)
    np.testing.assert_allclose(staged.events.t, one.events.t, atol=1e-8)
    np.testing.assert_allclose(staged.x, one.x, atol=1e-7)


def test_long_run_grows_the_log_without_loss():
    # The kernel is given room for about 12 events a second; a 2400 s run with every
    # passage logged fills it several times over and the run goes on.
    res = simulate(t_end=2400.0)
    assert res.ok and len(res.events) > 10_000
    assert np.all(np.diff(res.events.t) >= 0)
    assert len(res.events.t.base if res.events.t.base is not None else res.events.t) \
        == len(res.events)  # simulate() keeps only the log's rows


def _copy(log):
    return [np.array(a) for a in (log.t, log.kind, log.side, log.x_before, log.x_after,
                                  log.energy_dissipated)]


def _equal(a, b):
    return all(np.array_equal(u, v) for u, v in zip(_copy(a), _copy(b)))


def test_log_views_stay_valid_and_windows_match_masks():
    """Windows of the log are views found by bisection: the same rows as a mask gives,
    and rows once logged never change while the run (or a fork of it) goes on."""
    sim = Simulator(lr=0.1, torque=300.0)
    seen = []
    for t in np.arange(5.0, 400.0, 7.3):  # many short stretches: the buffer grows
        sim.advance(t)
        ev = sim.events
        seen.append((sim.events_since(t - 20.0), _copy(sim.events_since(t - 20.0))))
        mask = ev.t >= t - 20.0
        assert np.array_equal(sim.events_since(t - 20.0).t, ev.t[mask])
        w = ev.window(t - 30.0, ev.t[-1] if len(ev) else t)
        assert np.array_equal(w.x_before, ev.x_before[(ev.t >= t - 30.0)
                                                     & (ev.t <= (ev.t[-1] if len(ev) else t))])
    n = len(sim.events)
    same, other = sim.fork(), sim.fork()
    other.set_recording(turns=False, zero_passages=False)  # logs fewer rows than sim
    same.advance(500.0)
    other.advance(500.0)
    rows = _copy(other.events)
    assert len(sim.events) == n and len(same.events) > len(other.events) > n
    sim.advance(500.0)
    assert _equal(sim.events, same.events)  # the same run, in two logs
    assert all(np.array_equal(a, b) for a, b in zip(_copy(other.events), rows))
    for view, rows in seen:
        assert all(np.array_equal(a, b) for a, b in zip(_copy(view), rows))
    ev = sim.events
    assert len(ev.window(100.0, 50.0)) == 0 and len(ev.window(ev.t[3], ev.t[3])) >= 1


def test_every_event_sits_on_its_guard():
    bell = heart_of_lodz()
    res = simulate(bell, lr=0.2, torque=229.6, t_end=200.0)
    ev = res.events
    kinds = {k: EVENT_KINDS.index(k) for k in EVENT_KINDS}
    for name in EVENT_KINDS:
        assert name in {tr.kind for tr in TRANSITIONS}
    r = ev.x_before[:, 1] - ev.x_before[:, 0]
    imp = np.isin(ev.kind, [kinds["impact"], kinds["stick"]])
    np.testing.assert_allclose(np.abs(r[imp]), bell.alpha, atol=1e-9)
    zone = np.isin(ev.kind, [kinds["zone_enter"], kinds["zone_exit"]])
    np.testing.assert_allclose(np.abs(ev.x_before[zone, 0]), MOTOR_ZONE, atol=1e-9)
    turn = np.isin(ev.kind, [kinds["bell_turn"], kinds["motor_reverse"]])
    np.testing.assert_allclose(ev.x_before[turn, 2], 0.0, atol=1e-9)
    # The motor reverses only inside its zone.
    rev = ev.kind == kinds["motor_reverse"]
    assert np.all(np.abs(ev.x_before[rev, 0]) <= MOTOR_ZONE + 1e-9)
    zero = ev.kind == kinds["clapper_zero"]
    np.testing.assert_allclose(ev.x_before[zero, 1], 0.0, atol=1e-9)
    ct = ev.kind == kinds["clapper_turn"]
    np.testing.assert_allclose(ev.x_before[ct, 3], 0.0, atol=1e-9)
    # Zone entries and exits alternate.
    z = ev.kind[zone]
    assert np.all(z[1:] != z[:-1])


def test_samples_match_a_run_that_ends_there():
    res = simulate(lr=0.0, torque=229.6, t_end=50.0, sample_rate=4.0, sample_from=30.0)
    assert res.sample_t[0] == 30.0 and res.sample_t[-1] == 50.0 and len(res.sample_t) == 81
    for k in (5, 37, 80):
        other = simulate(lr=0.0, torque=229.6, t_end=float(res.sample_t[k]))
        np.testing.assert_allclose(res.sample_x[k], other.x, atol=1e-8)


def test_event_rate_bound_stops_with_status():
    res = simulate(lr=0.2, torque=229.6, t_end=60.0, options=SimulationOptions(max_event_rate=3))
    assert res.status == "event_rate_exceeded"
    assert "events within one second" in res.message
    assert res.t < 60.0


def test_rest_start_convention_and_no_spurious_events():
    res = simulate(t_end=5.0)
    ev = res.events
    # sgn(0) = +1: the bell leaves rest towards +phi1.
    assert ev.t[0] > 0.05
    fin = simulate(t_end=0.5)
    assert fin.x[0] > 0 and fin.x[2] > 0


def test_bad_input_is_refused_with_names():
    with pytest.raises(ParameterError, match="x0"):
        simulate(t_end=1.0, x0=[0, 0, 0])
    with pytest.raises(ParameterError, match="clapper through the bell"):
        simulate(t_end=1.0, x0=[0, 1.0, 0, 0])
    with pytest.raises(ParameterError, match="t_end"):
        simulate(t_end=-1.0)
    with pytest.raises(ParameterError, match="torque"):
        simulate(t_end=1.0, torque=float("nan"))
    with pytest.raises(ParameterError, match="l_r"):
        simulate(t_end=1.0, lr=0.3)
    with pytest.raises(ParameterError, match="SimulationOptions.rtol"):
        SimulationOptions(rtol=0)
    with pytest.raises(ParameterError, match="launch"):
        simulate(t_end=1.0, launch=3)


def test_schedules_pieces_and_amplitudes(tmp_path):
    T, lr = 300.0, -0.5
    q = QuadraticLaunch()
    t = np.array([0.0, 60.0, 119.999, 120.0, 500.0])
    a = q.amplitude(t, T, lr)
    want = T * (1 + (T * abs(lr) / 200 - T * abs(lr) * t / 24000) ** 2)
    want[t >= 120] = T
    np.testing.assert_allclose(a, want, rtol=1e-12)
    assert q.peak(T, lr) == pytest.approx(T * (1 + (T * 0.5 / 200) ** 2))
    assert Constant().amplitude(7.0, T) == T
    p = tmp_path / "launch.csv"
    p.write_text("t_start,t_end,amplitude\n0,10,500\n20,30,-100\n")
    s = PiecewiseConstant.from_csv(p)
    np.testing.assert_allclose(s.amplitude([5, 15, 25, 35], T), [500, T, -100, T])
    s.to_csv(tmp_path / "again.csv")
    assert PiecewiseConstant.from_csv(tmp_path / "again.csv") == s
    p.write_text("t_start,t_end,amplitude\n0,10,500\n5,30,1\n")
    with pytest.raises(ParameterError, match="row 2"):
        PiecewiseConstant.from_csv(p)
    p.write_text("start,end\n0,1\n")
    with pytest.raises(ParameterError, match="header"):
        PiecewiseConstant.from_csv(p)
    p.write_text("t_start,t_end,amplitude\n0,x,1\n")
    with pytest.raises(ParameterError, match=r"launch.csv:2"):
        PiecewiseConstant.from_csv(p)


def test_table_schedule_drives_the_simulator():
    # A table equal to the constant drive gives the constant run; a stronger
    # first minute pumps the bell up sooner.
    same = simulate(t_end=100.0, launch=PiecewiseConstant(((0.0, 60.0, 229.6),)))
    base = simulate(t_end=100.0)
    np.testing.assert_allclose(same.impacts.t, base.impacts.t, atol=1e-9)
    strong = simulate(t_end=100.0, launch=PiecewiseConstant(((0.0, 60.0, 459.2),)))
    assert strong.impacts.t[0] < base.impacts.t[0]



def test_the_launch_keyword_and_its_deprecated_name():
    """``schedule=`` still gives the launch, with a DeprecationWarning; both names are an
    error naming them."""
    want = simulate(t_end=60.0, launch="quadratic")
    with pytest.warns(DeprecationWarning, match=r"simulate\(schedule=...\) is deprecated"):
        old = simulate(t_end=60.0, schedule="quadratic")
    np.testing.assert_array_equal(old.events.t, want.events.t)
    assert isinstance(want.schedule, QuadraticLaunch)
    with pytest.warns(DeprecationWarning, match="Simulator"):
        Simulator(schedule="quadratic")
    for make in (simulate, Simulator):
        with pytest.raises(ParameterError, match="give launch= only"):
            make(**({"t_end": 1.0} if make is simulate else {}), launch="quadratic",
                 schedule="quadratic")


def test_to_pandas_and_dict():
    res = simulate(t_end=60.0)
    df = res.to_pandas()
    assert len(df) == len(res.events)
    assert set(df.kind.unique()) <= set(EVENT_KINDS)
    d = res.to_dict()
    assert d["status"] == "ok" and len(d["impacts"]) == len(res.impacts)
    assert {"t", "side", "w1_before", "w2_before", "w1_after", "w2_after",
            "energy_dissipated"} <= set(d["impacts"][0])


def test_staged_run_through_an_event_just_before_a_stage_end():
    """A stage whose end falls a rounding after an event must not stop the run.

    Found by the closed-loop controller: at ``t = 4.5467`` an event is located one
    rounding before the stage end, and the remainder (1e-15 s) was below the
    smallest step, so every later ``advance`` answered ``step_too_small``.
    """
    import numpy as np

    from bellopt.sim import PiecewiseConstant, SimulationOptions, Simulator, simulate

    sch = PiecewiseConstant([(0, 1.672134, 550.0), (1.672134, 21.6, 549.4466)])
    opts = SimulationOptions(record_zero_passages=False)
    s = Simulator(lr=0.15, torque=275, launch=sch, options=opts)
    status = [s.advance(t) for t in (1.61, *np.arange(3.5467, 22.0, 1.0), 30.0)]
    assert set(status) == {"ok"} and s.t == 30.0
    one = simulate(lr=0.15, torque=275, launch=sch, t_end=30.0, options=opts)
    staged = s.result()
    assert len(staged.impacts) == len(one.impacts) > 10
    np.testing.assert_allclose(staged.impacts.t, one.impacts.t, rtol=0, atol=1e-8)
