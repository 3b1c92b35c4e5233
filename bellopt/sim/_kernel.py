"""The compiled event-driven integrator of the hybrid bell model (numba): the driver.

Private: :func:`bellopt.simulate` is the public entry. :func:`run` is a short
loop over the compiled parts: a DOP853 step with scipy's error control
(:mod:`bellopt.sim._integrator`), the location of the earliest event on the
step's interpolant and the transition there (:mod:`bellopt.sim._hybrid`), and the
dense samples. The equations come from :mod:`bellopt.sim._generated`.

The arguments are grouped in named tuples (all arrays in them are updated in
place, so that a call can be resumed):

- :class:`State`: ``x`` (4,) continuous state; ``ds`` int64 (6,) discrete
  state ``mode`` (0 free flight, 1 stuck), ``sigma`` (contact side while
  stuck), ``zone`` (1 inside the motor zone), ``sb`` (bell's direction of
  motion, the motor's ``sgn(w1)``), ``sc`` (sign of ``phi2``), ``sw``
  (clapper's direction of motion); ``armed`` int64 (7,) (a guard that fired
  waits to turn positive before it can fire again); ``clock`` (5,) the time,
  the next step size, the controller's last size outside and inside the
  motor zone (0: none yet) and the cap on the steps of the current zone pass
  (inf outside the zone); ``counters`` int64 (5,) steps, rejected steps, the
  event-rate window's start and count, dense samples written;
- :class:`Model`: parameter vector, schedule breakpoints and quadratic pieces;
- :class:`Options`: tolerances and what is logged;
- :class:`Log`, :class:`Samples`: the output arrays.
"""
import math
from collections import namedtuple

import numpy as np
from numba import njit

from ._generated import params_tuple
from ._hybrid import (
    G_BELL_DIR,
    G_CLAPPER_DIR,
    G_CLAPPER_ZERO,
    N_GUARDS,
    ZI,
    any_fired,
    contact_bound,
    guards,
    locate,
    locate_passages,
    transition,
)
from ._integrator import accepted_step, amp, dense_eval, dense_prepare, rhs, step

__all__ = [
    "DONE",
    "EVENT_RATE",
    "LOG_FULL",
    "NONFINITE",
    "N_GUARDS",
    "STEP_TOO_SMALL",
    "Log",
    "Model",
    "Options",
    "Samples",
    "Work",
    "State",
    "init_discrete",
    "new_log",
    "new_work",
    "new_state",
    "options",
    "run",
    "set_recording",
]

# Statuses.
DONE, LOG_FULL, EVENT_RATE, STEP_TOO_SMALL, NONFINITE = range(5)
# "No event in this step"; typed as the guards' indices are, so that the transition is
# compiled for one signature only (a literal -1 made numba compile it twice).
NO_EVENT = np.int64(-1)
# Counters.
C_STEPS, C_REJECTED, C_RATE_T0, C_RATE_N, C_SAMPLES = range(5)

State = namedtuple("State", "x ds armed clock counters")
Model = namedtuple("Model", "p breaks coefs")
Options = namedtuple("Options", "rtol atol hmax stick_speed max_rate ttol turns zero")
Log = namedtuple("Log", "t kind side xb xa ed")
Samples = namedtuple("Samples", "t x")
Work = namedtuple("Work", "K Kr F xnew xt xe g0 g1 which when")


def new_state(x, h0):
    """A :class:`State` at ``t = 0`` with state ``x`` and first step ``h0`` (s)."""
    return State(np.array(x, dtype=float), np.zeros(6, np.int64), np.zeros(N_GUARDS, np.int64),
                 np.array([0.0, h0, 0.0, 0.0, np.inf]), np.zeros(5, np.int64))


def new_work():
    """Scratch arrays of :func:`run`. The compiled code runs without numba's reference
    counting (``_nrt=False``: it allocates nothing, and the atomic counts on every array
    handed to a helper cost a fifth of a run), so its arrays come from here."""
    return Work(np.empty((16, 4)), np.empty((16, 4)), np.empty((7, 4)), np.empty(4),
                np.empty(4), np.empty(4), np.empty(N_GUARDS), np.empty(N_GUARDS),
                np.empty(N_GUARDS, np.int64), np.empty(N_GUARDS))


def new_log(cap):
    """An empty :class:`Log` with room for ``cap`` events."""
    return Log(np.empty(cap), np.empty(cap, np.int64), np.empty(cap, np.int64),
               np.empty((cap, 4)), np.empty((cap, 4)), np.empty(cap))


def options(*, rtol, atol, max_step, stick_speed, max_event_rate, event_tol, turns, zero):
    """:class:`Options` with the types the compiled code expects (one signature)."""
    return Options(float(rtol), float(atol), float(max_step), float(stick_speed),
                   float(max_event_rate), float(event_tol), int(turns), int(zero))


def _sgn(v):
    return 1 if v >= 0.0 else -1


@njit(cache=True, inline='always')
def _start_rates(t, x, p, c, ds, opt, f, g):
    """f and the guards at ``(t, x)`` for the discrete state ``ds``."""
    u = amp(t, c) * float(ds[2] * ds[3])
    lam_x = rhs(x, p, u, ds[0], ds[1], f)
    guards(x, lam_x, ds, opt, p, g)


@njit(cache=True)
def init_discrete(st, model, opt):
    """Discrete state at a start from ``st.x`` (free flight).

    At ``w1 = 0`` the motor's ``sgn`` is +1 unless the bell is then
    accelerating the other way (so a bell at rest in the zone starts in +phi1).
    Signs of zero quantities follow their accelerations, so no event fires at t0.
    """
    x, ds, p = st.x, st.ds, params_tuple(model.p)
    amp0 = model.coefs[0, 0]
    ds[0] = 0
    ds[1] = 1
    ds[2] = 1 if abs(x[0]) <= p[ZI] else 0
    d = np.empty(4)
    ds[3] = 1
    if x[2] != 0.0:
        ds[3] = 1 if x[2] >= 0.0 else -1
    else:
        # ds[0], ds[1] (free flight, 0 and 1) rather than literals: a literal argument made
        # numba compile rhs a second time, for that signature (a tenth of a cold start).
        rhs(x, p, amp0 * ds[2], ds[0], ds[1], d)
        ds[3] = 1 if d[2] >= 0.0 else -1
    rhs(x, p, amp0 * ds[2] * ds[3], ds[0], ds[1], d)
    s3 = 1 if d[3] >= 0.0 else -1
    ds[4] = (1 if x[1] >= 0.0 else -1) if x[1] != 0.0 else \
        ((1 if x[3] >= 0.0 else -1) if x[3] != 0.0 else s3)
    ds[5] = (1 if x[3] >= 0.0 else -1) if x[3] != 0.0 else s3
    g = np.empty(N_GUARDS)
    _start_rates(0.0, x, p, model.coefs[0], ds, opt, d, g)
    for i in range(N_GUARDS):
        st.armed[i] = 1 if g[i] > 0.0 else 0


def set_recording(st, opt, turns, zero):
    """Options that log turning points / ``phi2 = 0`` passages from now on (or not).

    The signs their guards watch are re-read from the current state, so no
    spurious event fires. Returns the new :class:`Options`.
    """
    x, ds, armed = st.x, st.ds, st.armed
    if turns and not opt.turns:
        if ds[2] == 0:  # outside the motor zone the bell's direction was not tracked
            ds[3] = _sgn(x[2])
            armed[G_BELL_DIR] = int(ds[3] * x[2] > 0.0)
        ds[5] = _sgn(x[3])
        armed[G_CLAPPER_DIR] = int(ds[5] * x[3] > 0.0)
    if zero and not opt.zero:
        ds[4] = _sgn(x[1])
        armed[G_CLAPPER_ZERO] = int(ds[4] * x[1] > 0.0)
    return opt._replace(turns=int(turns), zero=int(zero))


@njit(cache=True, _nrt=False)
def _emit_samples(samples, n, F, x, t, hh, t_new, xt):
    """Dense samples with times in ``(t, t_new]`` from the step's interpolant; new count."""
    st, sx = samples.t, samples.x
    while n < st.shape[0] and st[n] <= t_new:
        dense_eval(F, x, (st[n] - t) / hh, xt)
        for j in range(4):
            sx[n, j] = xt[j]
        n += 1
    return n


@njit(cache=True, inline='always')
def _write(log, n, t, kind, side, xb, xa, ed):
    log.t[n] = t
    log.kind[n] = kind
    log.side[n] = side
    for j in range(4):
        log.xb[n, j] = xb[j]
        log.xa[n, j] = xa[j]
    log.ed[n] = ed


@njit(cache=True, inline='always')
def _over_rate(counters, t, max_rate):
    """Count an event at ``t`` in its one-second window; True beyond ``max_rate``."""
    if t - counters[C_RATE_T0] >= 1.0:
        counters[C_RATE_T0] = int(t)
        counters[C_RATE_N] = 0
    counters[C_RATE_N] += 1
    return counters[C_RATE_N] > max_rate


@njit(cache=True, inline='always')
def _log_passages(n_pass, which, when, log, n_log, t, hh, x, F, p, c, gate, ds, armed, g1, opt,
                  counters, xt, xe):
    """Log the recorded passages of a step from its interpolant and flip their signs.

    Returns ``(n_log, over_rate)``. Inlined into :func:`run`: a call hands over every
    field of every array and named tuple in its arguments (about 150 words here), which
    cost more than the logging itself.
    """
    over = False
    for k in range(n_pass):
        i = which[k]
        dense_eval(F, x, when[k] / hh, xt)
        kind, side, ed = transition(i, t + when[k], xt, xe, p, c, gate, ds, opt)
        _write(log, n_log, t + when[k], kind, side, xt, xe, ed)
        n_log += 1
        # The guard's sign flipped with ds; it waits to turn positive again.
        g1[i] = -g1[i]
        armed[i] = 0
        over = _over_rate(counters, t + when[k], opt.max_rate) or over
    return n_log, over


@njit(cache=True, inline='always')
def _step_limit(t, t_end, hmax, breaks, k_int):
    """Largest step from ``t`` and where it ends: ``hmax``, clipped to the next breakpoint
    and ``t_end``.

    Returns ``(h_lim, t_lim)``. ``t_lim`` is the breakpoint or ``t_end`` itself when one
    of them binds: ``t + (t_end - t)`` can fall one rounding short of ``t_end``, and a
    step that stops there leaves a remainder too small to integrate.
    """
    h_lim, t_lim = hmax, t + hmax
    if t_end - t <= h_lim:
        h_lim, t_lim = t_end - t, t_end
    if k_int < breaks.shape[0] - 1 and breaks[k_int + 1] - t <= h_lim:
        h_lim, t_lim = breaks[k_int + 1] - t, breaks[k_int + 1]
    return h_lim, t_lim


@njit(cache=True, inline='always')
def _state_at(tau, t, x, p, c, gate, mode, sigma, K, Kr, xnew):
    """The state at ``t + tau`` into ``xnew``, from a fresh step of that length."""
    if tau == 0.0:
        for j in range(4):
            xnew[j] = x[j]
        return
    for j in range(4):
        Kr[0, j] = K[0, j]
    step(t, x, tau, p, c, gate, mode, sigma, Kr, xnew)


@njit(cache=True, inline='always')
def _carry_on(K, g0, g1, armed):
    """No transition: the step's end starts the next step (FSAL), re-arming what turned positive."""
    for j in range(4):
        K[0, j] = K[12, j]
    for i in range(N_GUARDS):
        g0[i] = g1[i]
        if g1[i] > 0.0:
            armed[i] = 1


@njit(cache=True, inline='always')
def _apply(best, t, x, xe, p, c, gate, ds, opt, log, n_log, f, g0, armed):
    """Transition of guard ``best`` at ``(t, x)``: log it, jump ``x``, and compute f and the
    guards in the new discrete state (for the next step and the re-arming: the guard
    that fired, and any other at zero, waits to turn positive). Returns the new log count."""
    kind, side, ed = transition(best, t, x, xe, p, c, gate, ds, opt)
    _write(log, n_log, t, kind, side, x, xe, ed)
    for j in range(4):
        x[j] = xe[j]
    _start_rates(t, x, p, c, ds, opt, f, g0)
    for i in range(N_GUARDS):
        armed[i] = 1 if g0[i] > 0.0 and i != best else 0
    return n_log + 1


@njit(cache=True, _nrt=False)
def run(st, model, opt, log, samples, t_end, work):
    """Integrate from the state ``st`` to ``t_end`` or until the log is full (``work``: the
    scratch arrays of :func:`new_work`, reused between calls).

    Returns ``(status, n_log)``: why it stopped and the events written to ``log``.
    """
    x, ds, armed, counters = st.x, st.ds, st.armed, st.counters
    p, breaks, coefs = params_tuple(model.p), model.breaks, model.coefs
    t, h = st.clock[0], st.clock[1]
    cap = log.t.shape[0]
    n_samp = counters[C_SAMPLES]
    K, Kr, F, xnew, xt, xe = work.K, work.Kr, work.F, work.xnew, work.xt, work.xe
    g0, g1, which, when = work.g0, work.g1, work.which, work.when
    k_int = 0
    need_f = True
    n_log = 0
    status = DONE
    while True:
        # A step that ends on an event located just before t_end (or a breakpoint)
        # can leave a remainder below the round-off limit of a step: it counts as reached.
        tiny = 1e-14 * max(1.0, abs(t))
        if t >= t_end - tiny:
            t = max(t, t_end)
            break
        if n_log + N_GUARDS + 1 > cap:
            status = LOG_FULL
            break
        while k_int < breaks.shape[0] - 1 and t >= breaks[k_int + 1] - tiny:
            k_int += 1
            # The amplitude may jump here: f and the guards at t change.
            need_f = True
        c = coefs[k_int]
        gate = float(ds[2] * ds[3])
        mode, sigma = ds[0], ds[1]
        if need_f:
            _start_rates(t, x, p, c, ds, opt, K[0], g0)
            need_f = False
        # Step size: the controller's, within the limits and before a predicted contact.
        h_lim, t_lim = _step_limit(t, t_end, opt.hmax, breaks, k_int)
        hh = min(h, h_lim, st.clock[4])
        if mode == 0:
            hh = contact_bound(x, K[0], p[7], hh)
        hh, h_next, rejected, lam1 = accepted_step(t, x, hh, p, c, gate, mode, sigma, opt.rtol,
                                                   opt.atol, K, xnew, counters)
        if hh == 0.0:
            status = STEP_TOO_SMALL
            break
        counters[C_STEPS] += 1
        if not (math.isfinite(xnew[0]) and math.isfinite(xnew[1])
                and math.isfinite(xnew[2]) and math.isfinite(xnew[3])):
            status = NONFINITE
            break
        # A step cut short by a breakpoint or t_end says nothing against the
        # controller's size: keep it.
        if hh == h_lim and not rejected:
            h_next = max(h_next, h)
        guards(xnew, lam1, ds, opt, p, g1)
        fired = any_fired(x, xnew, ds, armed, g0, g1)
        dense = fired or (n_samp < samples.t.shape[0] and samples.t[n_samp] <= t + hh)
        if dense:
            dense_prepare(t, x, xnew, hh, p, c, gate, mode, sigma, K, F)
        best, tau, over = NO_EVENT, hh, False
        if fired:
            best, tau = locate(t, hh, x, xnew, F, p, c, gate, ds, armed, g0, g1, opt, xt)
            # Passages up to the event (or the step end) are logged now; the step goes on.
            n_pass = 0
            if g1[G_BELL_DIR] < 0.0 or g1[G_CLAPPER_ZERO] < 0.0 or g1[G_CLAPPER_DIR] < 0.0:
                n_pass = locate_passages(tau, t, hh, x, xnew, F, p, c, gate, ds, armed, g0, g1,
                                         opt, xt, which, when)
            if n_pass:
                n_log, over = _log_passages(n_pass, which, when, log, n_log, t, hh, x, F, p, c,
                                            gate, ds, armed, g1, opt, counters, xt, xe)
        if best >= 0 and tau < hh:
            # The state at the event from a fresh step of that length, not the interpolant.
            _state_at(tau, t, x, p, c, gate, mode, sigma, K, Kr, xnew)
        t_new = t_lim if tau == h_lim else t + tau
        if dense and n_samp < samples.t.shape[0]:
            n_samp = _emit_samples(samples, n_samp, F, x, t, hh, t_new, xt)
        for j in range(4):
            x[j] = xnew[j]
        t = t_new
        if best < 0:
            _carry_on(K, g0, g1, armed)
            h = h_next
            st.clock[2 + ds[2]] = h_next
            if over:
                status = EVENT_RATE
                break
            continue
        zone = ds[2]
        if tau > 0.0:
            h = max(h_next, 1e-6)
            st.clock[2 + zone] = h
        n_log = _apply(best, t, x, xe, p, c, gate, ds, opt, log, n_log, K[0], g0, armed)
        # The motor's profile makes the steps in the zone shorter than outside: a size
        # carried across a zone crossing would be rejected (or too short) there, so the
        # step starts from the controller's last size in the new zone state. Inside
        # the zone the error estimate swings by a factor of 3 from step to step (the
        # profile's peak at phi1 = 0), and growing past the size the last pass ended
        # with was rejected once per pass: that size caps the steps of the pass.
        if ds[2] != zone:
            if st.clock[2 + ds[2]] > 0.0:
                h = st.clock[2 + ds[2]]
            st.clock[4] = h if ds[2] == 1 and st.clock[3] > 0.0 else np.inf
        # Bound on events per second of model time.
        if _over_rate(counters, t, opt.max_rate) or over:
            status = EVENT_RATE
            break
    st.clock[0] = t
    st.clock[1] = h
    counters[C_SAMPLES] = n_samp
    return status, n_log
