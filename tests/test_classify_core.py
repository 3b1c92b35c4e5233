"""The classifier's compiled core (bellopt._periodicity) against a plain NumPy
formulation of the same rules, on simulated event logs: every number must agree
bit for bit (the compiled code does the same floating-point operations)."""
import math
from types import SimpleNamespace

import numpy as np
import pytest

import bellopt
from bellopt import _periodicity as P
from bellopt.classify import ClassifierOptions, classify
from bellopt.diagram._cell import _section_transient
from bellopt.sim import SimulationOptions, Simulator
from bellopt.sim.events import EVENT_KINDS, EventLog

K = {k: i for i, k in enumerate(EVENT_KINDS)}
IMPACTS = (K["impact"], K["stick"])
TURNS = (K["bell_turn"], K["motor_reverse"])


# ------------------------------------------------ the plain NumPy formulation

def _rows(log, mask):
    """The rows of ``mask`` (copies), of a log as short-named columns."""
    return SimpleNamespace(**{k: v[mask] for k, v in vars(log).items()})


def _columns(ev):
    return SimpleNamespace(t=ev.t, kind=ev.kind, side=ev.side, xb=ev.x_before, xa=ev.x_after,
                           ed=ev.energy_dissipated)


def _falling(log):
    return log.xb[:, 3] * log.xa[:, 3] < 0


def _dist(a, b):
    d = a - b
    d[:, :2] = (d[:, :2] + np.pi) % (2 * np.pi) - np.pi
    return np.abs(d).max(axis=1)


def _same_phase(n, last):
    i = np.arange(last + 1)
    return i + n * ((last - i) // n)


def _lag_error(seq, falling, n, settled, scale, t0, t1, tol):
    N = len(seq.t)
    r = _same_phase(n, N - 1)
    if np.any(seq.side != seq.side[r]) or np.any(falling != falling[r]):
        return math.inf
    per = seq.t[-1] - seq.t[-1 - n]
    if max(seq.t[0] - t0, t1 - seq.t[-1]) > per * (1 + tol):
        return math.inf
    d = np.diff(seq.t)
    err = float(np.max(np.abs(d - d[_same_phase(n, N - 2)]))) / per
    if settled:
        err = max(err, float(_dist(seq.xb, seq.xb[r]).max()) / scale)
    return err


def _transient(full, falling, n, lim):
    N = len(full.t)
    r = _same_phase(n, N - 1)
    ok = (full.side == full.side[r]) & (falling == falling[r]) & (_dist(full.xb, full.xb[r]) <= lim)
    bad = np.flatnonzero(~ok)
    first = 0 if len(bad) == 0 else bad[-1] + 1
    return float(full.t[first]) if first < N else math.nan


def _reference(ev, t1, judge, opts):
    """The classification's numbers, by masks over the log."""
    ev = _columns(ev)
    kind = ev.kind
    t0 = max(0.0, t1 - opts.window)
    win = _rows(ev, (ev.t >= t0) & (ev.t <= t1))
    out = dict(bell_amplitude=float(np.abs(win.xb[:, 0]).max()) if len(win.t) else 0.0,
               clapper_amplitude=float(np.abs(win.xb[:, 1]).max()) if len(win.t) else 0.0,
               max_energy_dissipated=float(win.ed.max()) if len(win.t) else 0.0)
    n_sticks = int(np.sum(win.kind == K["stick"]))
    n_imp = int(np.sum(np.isin(win.kind, IMPACTS)))
    kinds = (K["stick"],) if n_sticks else IMPACTS if n_imp else TURNS
    seq = _rows(win, np.isin(win.kind, kinds))
    full = _rows(ev, np.isin(kind, kinds))
    if not len(seq.t):
        return out, None
    if kinds == TURNS:
        t_imp = ev.t[np.isin(kind, IMPACTS)][-1:].max(initial=0.0)
        full = _rows(full, (full.t >= t_imp) & (full.t <= t1))
    course = (lambda log: np.zeros(len(log.t), bool)) if kinds == TURNS else _falling
    w = np.abs(seq.xb[:, 2:4]).max()
    scale = max(out["bell_amplitude"], float(w), 1e-12)
    settled = judge == "settled"
    tol = opts.settled_tol if settled else opts.perceived_tol
    errors = [_lag_error(seq, course(seq), n, settled, scale, t0, t1, tol)
              for n in range(1, opts.max_impacts_per_period + 1) if len(seq.t) >= 3 * n + 1]
    found = [n for n, e in enumerate(errors, 1) if e <= tol]
    if not found:
        return out, dict(errors=errors, scale=scale, n=0)
    n = found[0]
    out.update(periodicity_error=errors[n - 1], period=float(seq.t[-1] - seq.t[-1 - n]),
               transient_time=_transient(full, course(full), n, opts.transient_tol * scale))
    if kinds != TURNS:
        imp = _rows(win, np.isin(win.kind, IMPACTS))
        lo = seq.t[-1 - n] + 1e-12 if n_sticks else seq.t[-n]
        last = _rows(imp, (imp.t >= lo) & (imp.t <= seq.t[-1]))
        out.update(impacts_per_period=len(last.t), sides=tuple(int(s) for s in last.side),
                   courses=tuple("falling" if f else "flying" for f in _falling(last)))
    return out, dict(errors=errors[:n], scale=scale, n=n)


# ------------------------------------------------ simulated logs

# (lr, torque, t_end): cells whose 2-minute logs show the schemes (no impact,
# other, falling 2, sticking, falling 1, double kiss), and longer runs on the
# flying side.
CELLS = [(-1.30, 100.0, 120.0), (0.02, 100.0, 120.0), (0.10, 100.0, 120.0),
         (0.22, 100.0, 120.0), (-0.02, 150.0, 120.0), (0.14, 300.0, 120.0),
         (-0.78, 150.0, 400.0), (-0.94, 150.0, 400.0)]


@pytest.fixture(scope="module")
def runs():
    return [bellopt.simulate(lr=lr, torque=T, t_end=t_end) for lr, T, t_end in CELLS]


def _same(a, b):
    """Equal bit for bit (floats, NaN included) or equal (anything else)."""
    if isinstance(a, float) or isinstance(b, float):
        return np.float64(a).tobytes() == np.float64(b).tobytes()
    return a == b


def _views(res):
    """The whole run, and windows ending before its end (as the early-stop test sees them)."""
    yield res.events, res.t
    for frac in (0.6, 0.85):
        t = res.t * frac
        yield res.events.window(0.0, t), t


def test_classification_numbers_match_numpy(runs):
    schemes = set()
    for res, judge in ((r, j) for r in runs for j in ("settled", "perceived")):
        for ev, t1 in _views(res):
            opts = ClassifierOptions(window=40.0 if judge == "perceived" else 60.0)
            c = classify(SimpleNamespace(events=ev, t=t1, status="ok", message=""), judge=judge,
                         options=opts)
            ref, _ = _reference(ev, t1, judge, opts)
            for k, v in ref.items():
                assert _same(getattr(c, k), v), (res.lr, res.torque, t1, k, getattr(c, k), v)
            schemes.add(c.scheme)
    # The logs cover the branches of the core: impacts, sticks, none; periodic or not.
    assert {"no_impact", "sticking", "falling_2", "falling_1", "other"} <= schemes


def test_lag_errors_and_transient_match_numpy(runs):
    """Every lag error tried and the transient time, term by term."""
    opts = ClassifierOptions(window=60.0)
    checked = transients = 0
    for res in runs:
        ev = res.events
        t1 = res.t
        t0 = t1 - opts.window
        for judge in ("settled", "perceived"):
            ref, search = _reference(ev, t1, judge, opts)
            if search is None:
                continue
            win = (ev.t >= t0) & (ev.t <= t1)
            has_imp = np.isin(ev.kind[win], IMPACTS).any()
            kinds = IMPACTS if has_imp else TURNS
            if (ev.kind[win] == K["stick"]).any():
                kinds = (K["stick"], K["stick"])
            s = np.flatnonzero(win & np.isin(ev.kind, kinds)).astype(np.int64)
            for n, e in enumerate(search["errors"], 1):
                got = P.lag_error(ev.t, ev.side, ev.x_before, ev.x_after, s, bool(has_imp), n,
                                  judge == "settled", search["scale"], t0, t1,
                                  opts.settled_tol if judge == "settled" else opts.perceived_tol)
                assert _same(got, e), (res.lr, res.torque, judge, n, got, e)
                checked += 1
            if search["n"]:
                lo, hi = 0, len(ev)
                if not has_imp:
                    t_imp = ev.t[np.isin(ev.kind, IMPACTS)][-1:].max(initial=0.0)
                    lo = np.searchsorted(ev.t, t_imp)
                    hi = np.searchsorted(ev.t, t1, side="right")
                got = P.transient(ev.t, ev.kind, ev.side, ev.x_before, ev.x_after, lo, hi,
                                  kinds[0], kinds[1], bool(has_imp), search["n"],
                                  opts.transient_tol * search["scale"])
                assert _same(got, ref["transient_time"])
                transients += 1
    assert checked > 20 and transients > 5
    assert checked > 20


def test_state_distance_matches_numpy(runs):
    """Angles wrapped modulo 2 pi as NumPy's remainder does, on states of real events."""
    xb = np.concatenate([r.events.x_before for r in runs])
    xb = np.concatenate([xb, xb[:, :] + np.array([2 * np.pi, -4 * np.pi, 0.0, 0.0])])
    rng = np.random.default_rng(1)
    i, j = rng.integers(0, len(xb), 2000), rng.integers(0, len(xb), 2000)
    ref = _dist(xb[i], xb[j])
    got = np.array([P.state_distance(xb, a, b) for a, b in zip(i, j)])
    assert np.array_equal(got, ref)


def test_section_transient_matches_numpy():
    """A motion without impacts: the transient on the motor zone's events, as the diagram
    cells measure it (turning points not logged), against the log of those events built
    by copying them out and relabelling them as turning points."""
    opts = ClassifierOptions(window=120.0)
    sim = Simulator(lr=-0.5, torque=100.0,
                    options=SimulationOptions(record_turns=False, record_zero_passages=False))
    sim.advance(1000.0)
    res = sim.result()
    ev = res.events
    imp = np.isin(ev.kind, IMPACTS)
    sec = np.isin(ev.kind, [K["zone_enter"], K["zone_exit"], K["motor_reverse"]])
    parts = [np.flatnonzero(imp), np.flatnonzero(sec)]
    idx = np.concatenate(parts)
    kind = np.concatenate([ev.kind[parts[0]], np.full(len(parts[1]), K["bell_turn"])])
    order = np.argsort(ev.t[idx], kind="stable")
    log = EventLog(ev.t[idx][order], kind[order], ev.side[idx][order], ev.x_before[idx][order],
                   ev.x_after[idx][order], ev.energy_dissipated[idx][order])
    ref, _ = _reference(log, res.t, "settled", opts)
    got = _section_transient(res, SimpleNamespace(classifier=opts))
    assert math.isfinite(got) and _same(got, ref["transient_time"])


def test_a_log_out_of_time_order_is_refused(runs):
    ev = runs[2].events
    swap = np.arange(len(ev))
    swap[[10, 11]] = [11, 10]
    log = EventLog(ev.t[swap], ev.kind[swap], ev.side[swap], ev.x_before[swap],
                   ev.x_after[swap], ev.energy_dissipated[swap])
    with pytest.raises(ValueError, match="not in time order"):
        classify(SimpleNamespace(events=log, t=runs[2].t, status="ok", message=""))
