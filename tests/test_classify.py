"""Tests of bellopt.classify: pattern rules on hand-built event logs, and
regression cases on simulated runs (cells of the (l_r, T) map, from rest)."""
import json
import math
from types import SimpleNamespace

import numpy as np
import pytest

import bellopt
from bellopt.classify import SCHEMES, Classification, ClassifierOptions, classify, transient_time
from bellopt.sim.events import EVENT_KINDS, EventLog

ALPHA = 0.5349
T_SETTLED = 2400.0  # 38 min of transient + 2 min recorded, as in the paper


# ---------------------------------------------------------------- synthetic logs

def _log(rows):
    """EventLog from rows (t, kind, side, x_before, x_after, energy), sorted by time."""
    rows = sorted(rows, key=lambda r: r[0])
    if not rows:
        return EventLog.concatenate([])
    t, kind, side, xb, xa, ed = zip(*rows)
    return EventLog(np.array(t, float), np.array([EVENT_KINDS.index(k) for k in kind]),
                    np.array(side, int), np.array(xb, float), np.array(xa, float),
                    np.array(ed, float))


def _impact(t, side, falling, scale=1.0, phase=0, kind="impact"):
    """One impact row; ``phase`` makes the states of different impacts of a period differ."""
    phi1 = -side * 0.68 * scale
    w2 = side * (0.6 + 0.1 * phase) * scale
    xb = (phi1, phi1 + side * ALPHA, -side * 0.3 * scale, w2)
    xa = (phi1, phi1 + side * ALPHA, -side * 0.27 * scale, -0.8 * w2 if falling else 0.3 * w2)
    return (t, kind, side, xb, xa, 16.0 * scale ** 2)


def _train(pattern, period, t_end, t_start=0.0, growth=0.0, stretch=0.0):
    """Impacts repeating ``pattern`` = [(side, falling), ...] evenly within each period.

    growth: relative growth of the states per period; stretch: relative growth of
    the period per period."""
    rows, t, k = [], t_start, 0
    while True:
        p = period * (1 + stretch) ** k
        for j, (side, falling) in enumerate(pattern):
            tj = t + p * (j + 0.5) / len(pattern)
            if tj > t_end:
                return rows
            rows.append(_impact(tj, side, falling, scale=(1 + growth) ** k, phase=j))
        t, k = t + p, k + 1


def _result(rows, t_end, status="ok"):
    """The parts of a SimulationResult that classify reads."""
    return SimpleNamespace(events=_log(rows), t=float(t_end), status=status, message=status)


F, Y = True, False  # falling, flying


@pytest.mark.parametrize("pattern, scheme, n", [
    ([(-1, F)], "falling_1", 1),
    ([(+1, Y)], "flying_1", 1),
    ([(-1, F), (+1, F)], "falling_2", 2),
    ([(+1, Y), (-1, Y)], "flying_2", 2),
    ([(+1, F), (+1, Y), (-1, F), (-1, Y)], "double_kiss", 4),
    ([(-1, F), (+1, Y)], "other", 2),                       # mixed courses
    ([(-1, F), (-1, F)], "other", 2),                       # two different hits, one side
    ([(-1, F), (+1, F), (+1, F)], "other", 3),              # periodic, not named
    ([(+1, F), (-1, F), (+1, Y), (-1, Y)], "other", 4),     # sides interleaved: no double kiss
    ([(+1, Y), (+1, F), (-1, Y), (-1, F)], "other", 4),     # flying before falling
    ([(-1, Y), (+1, F), (+1, Y), (-1, F)], "double_kiss", 4),  # a double kiss, other phase
])
def test_pattern_rules(pattern, scheme, n):
    c = classify(_result(_train(pattern, 3.0, 300.0), 300.0))
    assert c.scheme == scheme
    assert c.impacts_per_period == n
    assert c.period == pytest.approx(3.0)
    assert len(c.sides) == len(c.courses) == c.impacts_per_period
    assert c.window == (180.0, 300.0)


def test_smallest_period_wins():
    # Identical impacts every 1.5 s also repeat with lag 2, 3, ...: n = 1 is reported.
    rows = [_impact(1.5 * i, -1, True) for i in range(1, 200)]
    c = classify(_result(rows, 300.0))
    assert (c.scheme, c.impacts_per_period, c.sides) == ("falling_1", 1, (-1,))
    assert c.period == pytest.approx(1.5)


def test_double_kiss_reports_sides_and_courses():
    c = classify(_result(_train([(+1, F), (+1, Y), (-1, F), (-1, Y)], 4.0, 300.0), 300.0))
    assert sorted(zip(c.sides, c.courses)) == [(-1, "falling"), (-1, "flying"),
                                                (+1, "falling"), (+1, "flying")]


def test_no_repeating_pattern_is_other():
    rng = np.random.default_rng(1)
    rows = [_impact(1.5 * i, int(rng.choice([-1, 1])), bool(rng.integers(2)), phase=i % 5)
            for i in range(1, 200)]
    c = classify(_result(rows, 300.0))
    assert c.scheme == "other" and math.isnan(c.period) and math.isnan(c.transient_time)
    assert "no repeating pattern" in c.message


def test_window_too_short():
    # 3 s period (2 impacts); a 7 s window holds 4 impacts < 3 periods' worth (7).
    rows = _train([(-1, F), (+1, F)], 3.0, 300.0)
    c = classify(_result(rows, 300.0), options=ClassifierOptions(window=7.0))
    assert c.scheme == "other" and "window too short" in c.message
    c = classify(_result(rows, 300.0), options=ClassifierOptions(window=10.0))
    assert c.scheme == "falling_2"


def test_impacts_that_die_out_are_not_periodic():
    # Regular falling_2 impacts stop 40 s before the end: the window is not filled.
    c = classify(_result(_train([(-1, F), (+1, F)], 3.0, 260.0), 300.0))
    assert c.scheme == "other"


def test_sticking_takes_precedence():
    rows = _train([(-1, F), (+1, F)], 3.0, 300.0)
    stick = _impact(250.1, +1, False, kind="stick")
    c = classify(_result(rows + [stick], 300.0))
    assert c.scheme == "sticking" and "stick" in c.message
    # A stick before the window does not count.
    stick_early = _impact(100.1, +1, False, kind="stick")
    assert classify(_result(rows + [stick_early], 300.0)).scheme == "falling_2"


def test_periodic_sticks_give_the_period():
    rows = []
    for k in range(100):  # per period: falling impact, 2 bounces, stick; on each side in turn
        side, t = (-1) ** k, 4.0 * k
        rows += [_impact(t + 0.1, side, True), _impact(t + 0.2, side, False, phase=1),
                 _impact(t + 0.25, side, False, phase=2), _impact(t + 0.27, side, False,
                                                                 phase=3, kind="stick")]
    c = classify(_result(rows, 400.0))
    assert c.scheme == "sticking"
    assert c.period == pytest.approx(8.0)
    assert c.impacts_per_period == 8
    assert c.courses[:4] == ("falling", "flying", "flying", "flying")


def test_perceived_accepts_slow_growth_settled_does_not():
    # State amplitude grows 0.2 % per period, timing constant: proper to the ear only.
    res = _result(_train([(-1, F), (+1, F)], 3.0, 300.0, growth=2e-3), 300.0)
    assert classify(res, judge="settled").scheme == "other"
    c = classify(res, judge="perceived")
    assert c.scheme == "falling_2" and c.judge == "perceived" and c.window == (260.0, 300.0)
    # Both judges use the same window length when asked to.
    opts = ClassifierOptions(window=120.0)
    assert classify(res, judge="perceived", options=opts).scheme == "falling_2"
    assert classify(res, judge="settled", options=opts).scheme == "other"


def test_perceived_rejects_drifting_timing():
    # The period drifts 0.5 % per period: about 3 % over a 20 s window.
    res = _result(_train([(-1, F), (+1, F)], 3.0, 300.0, stretch=5e-3), 300.0)
    short = ClassifierOptions(window=20.0)
    assert classify(res, judge="perceived", options=short).scheme == "falling_2"  # 2.5 %
    opts = ClassifierOptions(window=60.0)
    assert classify(res, judge="perceived", options=opts).scheme == "other"


def test_no_impact_from_bell_turns():
    rows = [_impact(5.0, -1, True)]  # an early impact, long before the window
    for i in range(1, 250):
        s = (-1) ** i
        rows.append((1.2 * i, "bell_turn", s, (-s * 0.5, -s * 0.45, 0.0, s * 0.1),
                     (-s * 0.5, -s * 0.45, 0.0, s * 0.1), 0.0))
    c = classify(_result(rows, 300.0))
    assert c.scheme == "no_impact" and c.impacts_per_period == 0 and c.sides == ()
    assert c.period == pytest.approx(2.4)
    assert c.bell_amplitude == pytest.approx(0.5)
    assert c.transient_time == pytest.approx(6.0)  # first turning point after the impact


def test_transient_time_synthetic():
    # Falling_2 whose state converges: deviation 0.5 * 0.8^k per impact (k = 0, 1, ...).
    rows = []
    for k in range(200):
        side = (-1) ** k
        rows.append(_impact(1.5 * (k + 1), side, True, scale=1 + 0.5 * 0.8 ** k))
    res = _result(rows, 301.0)
    # Every coordinate deviates by delta_k = 0.5 * 0.8^k times its final size; the
    # largest, 0.68 (|phi1|, |phi2|), is also the amplitude scale, so impact k is on
    # the attractor once delta_k <= transient_tol = 1e-2.
    k_first = math.ceil(math.log(1e-2 / 0.5) / math.log(0.8))
    tt = transient_time(res)
    assert tt == pytest.approx(1.5 * (k_first + 1))
    idx = int(round(tt / 1.5)) - 1
    ref = {+1: rows[-1][3] if rows[-1][2] == 1 else rows[-2][3],
           -1: rows[-1][3] if rows[-1][2] == -1 else rows[-2][3]}
    dev = [np.max(np.abs(np.subtract(r[3], ref[r[2]]))) for r in rows]
    assert max(dev[idx:]) <= 1e-2 * 0.68 + 1e-12 < dev[idx - 1]


def test_run_that_stopped_early_is_other():
    res = _result(_train([(-1, F), (+1, F)], 3.0, 300.0), 300.0, status="event_rate_exceeded")
    c = classify(res)
    assert c.scheme == "other" and "event_rate_exceeded" in c.message
    assert math.isnan(transient_time(res))


def test_to_dict_is_json_ready():
    c = classify(_result(_train([(-1, F), (+1, F)], 3.0, 300.0), 300.0))
    d = c.to_dict()
    assert json.loads(json.dumps(d, allow_nan=False)) == d
    assert d["sides"] == list(c.sides) and isinstance(d["period"], float)
    assert all(type(v) in (str, int, float, list, type(None)) for v in d.values())
    other = classify(_result([], 300.0)).to_dict()
    assert other["period"] is None and other["transient_time"] is None
    json.dumps(other, allow_nan=False)


def test_bad_judge_and_options():
    res = _result(_train([(-1, F), (+1, F)], 3.0, 300.0), 300.0)
    with pytest.raises(ValueError, match="judge.*'loud'"):
        classify(res, judge="loud")
    for bad in (dict(window=-1.0), dict(window=float("nan")), dict(settled_tol=0.0),
                dict(perceived_tol=-0.1), dict(transient_tol=float("inf")),
                dict(max_impacts_per_period=0), dict(max_impacts_per_period=2.5)):
        with pytest.raises(ValueError, match=next(iter(bad))):
            ClassifierOptions(**bad)


# ---------------------------------------------------------------- simulated runs

@pytest.fixture(scope="module")
def reference():
    return bellopt.simulate(t_end=T_SETTLED)


def test_reference_bell_is_falling_2(reference):
    c = classify(reference)
    assert isinstance(c, Classification) and c.scheme == "falling_2"
    assert c.impacts_per_period == 2 and sorted(c.sides) == [-1, 1]
    assert c.courses == ("falling", "falling")
    assert c.period == pytest.approx(2 * 1.532, abs=2e-3)
    assert c.bell_amplitude == pytest.approx(0.69, abs=5e-3)
    assert c.clapper_amplitude < c.bell_amplitude  # model reference: falling clapper swings less
    assert c.periodicity_error < 1e-6 and c.max_energy_dissipated > 0
    assert classify(reference, judge="perceived").scheme == "falling_2"


def test_reference_transient_time(reference):
    tt = transient_time(reference)
    assert 0 < tt < reference.t
    assert tt == classify(reference).transient_time
    # Independent check: match impacts by side with the last impact on that side.
    imp = reference.impacts
    x = imp.x_before[:, [0, 2, 3]]
    ref = {s: x[np.flatnonzero(imp.side == s)[-1]] for s in (-1, 1)}
    scale = max(0.69, np.abs(x[-20:, 1:]).max())
    dev = np.array([np.abs(x[i] - ref[imp.side[i]]).max() / scale for i in range(len(imp))])
    after = imp.t >= tt
    assert np.all(dev[after] <= 1e-2)
    assert dev[np.flatnonzero(after)[0] - 1] > 1e-2  # the impact just before is off


def test_perceived_early_settled_later():
    # After 2 minutes from rest the reference bell already sounds proper (perceived),
    # but it is not yet settled (its transient lasts over 2 min).
    run = bellopt.simulate(t_end=120.0)
    opts = ClassifierOptions(window=20.0)
    assert classify(run, judge="perceived", options=opts).scheme == "falling_2"
    assert classify(run, judge="settled", options=opts).scheme == "other"


# Cells found by exploring lr in -1.3..0.23, T in 100..625 from rest (t_end = 2400 s),
# each chosen inside a region of its scheme. Regression values for the simulator as is.
MAP_CASES = [
    (0.0, 229.6, "falling_2"),
    (-0.05, 200.0, "falling_1"),
    (-1.0, 600.0, "flying_2"),
    (-1.1, 412.5, "flying_1"),
    (0.15, 275.0, "double_kiss"),
    (0.2, 300.0, "sticking"),
    (-0.35, 250.0, "no_impact"),
    (-0.7, 100.0, "no_impact"),
    (-0.7, 300.0, "other"),
]


@pytest.mark.parametrize("lr, torque, scheme", MAP_CASES)
def test_map_regression(lr, torque, scheme):
    run = bellopt.simulate(lr=lr, torque=torque, t_end=T_SETTLED)
    assert run.ok
    c = classify(run)
    assert c.scheme == scheme, c.message
    assert c.scheme in SCHEMES
    if scheme in ("falling_2", "flying_2"):  # the clapper swings less / more
        assert (c.clapper_amplitude < c.bell_amplitude) == (scheme == "falling_2")
    if scheme != "other":
        assert 0 < c.transient_time < run.t and c.period > 0
    else:
        assert math.isnan(c.transient_time)


def test_transient_time_with_a_launch():
    run = bellopt.simulate(lr=0.1, torque=412.5, t_end=T_SETTLED, launch="quadratic")
    c = classify(run)
    assert c.scheme == "falling_2"
    assert 0 < transient_time(run) < 120.0
