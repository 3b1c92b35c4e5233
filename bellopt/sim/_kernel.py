"""The compiled event-driven integrator of the hybrid bell model (numba).

Private: :func:`bellopt.simulate` is the public entry. The equations come from
:mod:`bellopt._generated` (generated from the CasADi model); this module only
holds the integrator (DOP853 with scipy's error control), the event logic and
the discrete state machine.

Events are located by root-finding on the integrator itself: the state at a
time ``tau`` inside an accepted step is computed by a fresh DOP853 step of
length ``tau`` from the step's start, so the located event is as accurate as
the integration, with no interpolant in between.

Discrete state ``ds`` (int64[6]): ``mode`` (0 free flight, 1 stuck),
``sigma`` (contact side while stuck), ``zone`` (1 inside the motor zone),
``sb`` (bell's direction of motion, the motor's ``sgn(w1)``), ``sc``
(sign of ``phi2``), ``sw`` (clapper's direction of motion).
"""
import math

import numpy as np
from numba import njit

from . import _generated as G
from ._dop853 import _A_EXTRA, _B, _C, _C_EXTRA, _D, _E3, _E5, _NZ_IDX, _NZ_PTR, _NZ_VAL

# Event kinds (index into bellopt.events.EVENT_KINDS).
IMPACT, STICK, RELEASE, ZONE_ENTER, ZONE_EXIT, MOTOR_REVERSE, BELL_TURN, CLAPPER_ZERO, \
    CLAPPER_TURN = range(9)
# Guards (index into the guard vector).
G_IMPACT_P, G_IMPACT_M, G_RELEASE, G_ZONE, G_BELL_DIR, G_CLAPPER_ZERO, G_CLAPPER_DIR = range(7)
N_GUARDS = 7
# Statuses.
DONE, LOG_FULL, EVENT_RATE, STEP_TOO_SMALL, NONFINITE = range(5)
# Float options.
O_RTOL, O_ATOL, O_HMAX, O_STICK, O_RATE, O_TTOL = range(6)
# Int options.
O_TURNS, O_ZERO = range(2)

ZONE = G.MOTOR_ZONE  # one home: bellopt.sim.model, copied by the code generator
INACTIVE = 1.0

_SAFETY, _MIN_FACTOR, _MAX_FACTOR = 0.9, 0.2, 10.0
# Stages that enter the error estimate (the others have zero weight in both estimators).
_E_IDX = np.flatnonzero((_E5 != 0.0) | (_E3 != 0.0)).astype(np.int64)


@njit(cache=True)
def _rhs(x, p, u, mode, sigma, out):
    if mode == 0:
        d = G.free_rhs(x, p, u)
    else:
        r = G.stuck_rhs(x, p, u, float(sigma))
        d = (r[0], r[1], r[2], r[3])
    out[0] = d[0]
    out[1] = d[1]
    out[2] = d[2]
    out[3] = d[3]


@njit(cache=True)
def _amp(t, c):
    return c[0] + t * (c[1] + t * c[2])


@njit(cache=True)
def _step(t, x, h, p, c, gate, mode, sigma, K, xs, xnew):
    """One DOP853 step of length ``h`` from ``(t, x)``; ``K[0]`` holds f(t, x).

    ``gate`` = ``sb * zone`` (motor sign and on/off); stages 1..11 go into K.
    """
    for i in range(1, 12):
        a0 = 0.0
        a1 = 0.0
        a2 = 0.0
        a3 = 0.0
        for q in range(_NZ_PTR[i], _NZ_PTR[i + 1]):
            m = _NZ_IDX[q]
            a = _NZ_VAL[q]
            a0 += a * K[m, 0]
            a1 += a * K[m, 1]
            a2 += a * K[m, 2]
            a3 += a * K[m, 3]
        xs[0] = x[0] + h * a0
        xs[1] = x[1] + h * a1
        xs[2] = x[2] + h * a2
        xs[3] = x[3] + h * a3
        u = _amp(t + _C[i] * h, c) * gate
        if mode == 0:
            d = G.free_rhs(xs, p, u)
            K[i, 0] = d[0]
            K[i, 1] = d[1]
            K[i, 2] = d[2]
            K[i, 3] = d[3]
        else:
            e = G.stuck_rhs(xs, p, u, float(sigma))
            K[i, 0] = e[0]
            K[i, 1] = e[1]
            K[i, 2] = e[2]
            K[i, 3] = e[3]
    b0 = 0.0
    b1 = 0.0
    b2 = 0.0
    b3 = 0.0
    for m in range(12):
        b = _B[m]
        b0 += b * K[m, 0]
        b1 += b * K[m, 1]
        b2 += b * K[m, 2]
        b3 += b * K[m, 3]
    xnew[0] = x[0] + h * b0
    xnew[1] = x[1] + h * b1
    xnew[2] = x[2] + h * b2
    xnew[3] = x[3] + h * b3


@njit(cache=True)
def _error_norm(K, h, x, xnew, rtol, atol):
    e5 = 0.0
    e3 = 0.0
    for j in range(4):
        sc = atol + rtol * max(abs(x[j]), abs(xnew[j]))
        a5 = 0.0
        a3 = 0.0
        for q in range(_E_IDX.shape[0]):
            m = _E_IDX[q]
            a5 += _E5[m] * K[m, j]
            a3 += _E3[m] * K[m, j]
        e5 += (a5 / sc) ** 2
        e3 += (a3 / sc) ** 2
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    return abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * 4.0)


@njit(cache=True)
def _lam(x, p, u, sigma):
    return G.stuck_rhs(x, p, u, float(sigma))[4]


@njit(cache=True)
def _guards(x, p, u, ds, iopt, g):
    """Guard values for the current discrete state; an event fires when one turns negative."""
    mode, sigma, zone, sb, sc, sw = ds[0], ds[1], ds[2], ds[3], ds[4], ds[5]
    alpha = p[7]
    r = x[1] - x[0]
    if mode == 0:
        g[G_IMPACT_P] = alpha - r
        g[G_IMPACT_M] = alpha + r
        g[G_RELEASE] = INACTIVE
    else:
        g[G_IMPACT_P] = INACTIVE
        g[G_IMPACT_M] = INACTIVE
        g[G_RELEASE] = _lam(x, p, u, sigma)
    a = abs(x[0])
    g[G_ZONE] = (ZONE - a) if zone == 1 else (a - ZONE)
    g[G_BELL_DIR] = sb * x[2] if (zone == 1 or iopt[O_TURNS] != 0) else INACTIVE
    g[G_CLAPPER_ZERO] = sc * x[1] if iopt[O_ZERO] != 0 else INACTIVE
    g[G_CLAPPER_DIR] = sw * x[3] if iopt[O_TURNS] != 0 else INACTIVE


@njit(cache=True)
def _gdot(x, ds, i):
    """Rate of guard ``i`` where it is simple (impacts, zone); 0 = not watched for dips."""
    if i == G_IMPACT_P and ds[0] == 0:
        return -(x[3] - x[2])
    if i == G_IMPACT_M and ds[0] == 0:
        return x[3] - x[2]
    if i == G_ZONE:
        v = x[2] if x[0] >= 0.0 else -x[2]
        return -v if ds[2] == 1 else v
    return 0.0


@njit(cache=True)
def _contact_time(x, f, alpha):
    """Time to the next contact predicted by the quadratic Taylor model of ``r``.

    ``f`` is the state's rate (so ``f[2], f[3]`` are the accelerations). Used
    to end a step soon after a predicted contact, so that a tiny bounce (a
    rise and fall of the impact guard) never fits inside one step. inf if no
    contact is predicted.
    """
    best = math.inf
    r = x[1] - x[0]
    v = x[3] - x[2]
    a = f[3] - f[2]
    for side in (1.0, -1.0):
        g = alpha - side * r
        gd = -side * v
        gdd = -side * a
        # smallest tau > 0 with g + gd tau + gdd tau^2 / 2 = 0
        if gdd == 0.0:
            if gd < 0.0:
                best = min(best, -g / gd)
            continue
        disc = gd * gd - 2.0 * gdd * g
        if disc < 0.0:
            continue
        sq = math.sqrt(disc)
        for tau in ((-gd - sq) / gdd, (-gd + sq) / gdd):
            if tau > 0.0:
                best = min(best, tau)
    return best


@njit(cache=True)
def _sgn(v):
    return 1 if v >= 0.0 else -1


@njit(cache=True)
def init_discrete(x, p, amp0, iopt, ds, armed):
    """Discrete state at a start from ``x`` (free flight).

    At ``w1 = 0`` the motor's ``sgn`` is +1 unless the bell is then
    accelerating the other way (so a bell at rest in the zone starts in +phi1).
    Signs of zero quantities follow their accelerations, so no event fires at t0.
    """
    ds[0] = 0
    ds[1] = 1
    ds[2] = 1 if abs(x[0]) <= ZONE else 0
    d = np.empty(4)
    ds[3] = 1
    if x[2] != 0.0:
        ds[3] = _sgn(x[2])
    else:
        _rhs(x, p, amp0 * ds[2], 0, 1, d)
        ds[3] = _sgn(d[2])
    _rhs(x, p, amp0 * ds[2] * ds[3], 0, 1, d)
    ds[4] = _sgn(x[1]) if x[1] != 0.0 else (_sgn(x[3]) if x[3] != 0.0 else _sgn(d[3]))
    ds[5] = _sgn(x[3]) if x[3] != 0.0 else _sgn(d[3])
    g = np.empty(N_GUARDS)
    _guards(x, p, amp0 * ds[2] * ds[3], ds, iopt, g)
    for i in range(N_GUARDS):
        armed[i] = 1 if g[i] > 0.0 else 0


@njit(cache=True)
def _log(log_t, log_kind, log_side, log_xb, log_xa, log_ed, n, t, kind, side, xb, xa, ed):
    log_t[n] = t
    log_kind[n] = kind
    log_side[n] = side
    for j in range(4):
        log_xb[n, j] = xb[j]
        log_xa[n, j] = xa[j]
    log_ed[n] = ed


@njit(cache=True)
def _dense_prepare(t, x, xnew, h, p, c, gate, mode, sigma, K, xs, F):
    """Coefficients ``F`` (7, 4) of DOP853's 7th-order interpolant over the step.

    ``K[0..12]`` must hold the step's stages and f at its end; fills K[13..15].
    """
    for s in range(3):
        for j in range(4):
            acc = 0.0
            for m in range(13 + s):
                acc += _A_EXTRA[s, m] * K[m, j]
            xs[j] = x[j] + h * acc
        _rhs(xs, p, _amp(t + _C_EXTRA[s] * h, c) * gate, mode, sigma, K[13 + s])
    for j in range(4):
        dy = xnew[j] - x[j]
        F[0, j] = dy
        F[1, j] = h * K[0, j] - dy
        F[2, j] = 2.0 * dy - h * (K[12, j] + K[0, j])
        for r in range(4):
            acc = 0.0
            for m in range(16):
                acc += _D[r, m] * K[m, j]
            F[3 + r, j] = h * acc


@njit(cache=True)
def _dense_eval(F, x, s, out):
    """Interpolated state at fraction ``s`` of the step."""
    for j in range(4):
        y = 0.0
        for i in range(7):
            y += F[6 - i, j]
            y *= s if i % 2 == 0 else (1.0 - s)
        out[j] = x[j] + y


@njit(cache=True)
def _guard_at(tau, i, t, h, x, F, p, c, gate, ds, iopt, xt, g):
    """Value of guard ``i`` at ``t + tau`` on the interpolant (state left in ``xt``)."""
    _dense_eval(F, x, tau / h, xt)
    _guards(xt, p, _amp(t + tau, c) * gate, ds, iopt, g)
    return g[i]


@njit(cache=True)
def run(t, x, ds, armed, h, t_end, p, sched_t, sched_c, fopt, iopt,
        log_t, log_kind, log_side, log_xb, log_xa, log_ed, n_log,
        samp_t, samp_x, n_samp, counters):
    """Integrate from ``(t, x, ds)`` to ``t_end`` or until the log is full.

    ``x``, ``ds``, ``armed``, ``counters`` (steps, rejected steps, window start
    index, window count) are updated in place so that a call can be resumed.
    Returns ``(status, t, h, n_log, n_samp)``.
    """
    rtol, atol, hmax = fopt[O_RTOL], fopt[O_ATOL], fopt[O_HMAX]
    stick_speed, max_rate, ttol = fopt[O_STICK], fopt[O_RATE], fopt[O_TTOL]
    cap = log_t.shape[0]
    ns_cap = samp_t.shape[0]
    K = np.empty((16, 4))
    Kr = np.empty((16, 4))
    F = np.empty((7, 4))
    xs = np.empty(4)
    xnew = np.empty(4)
    xt = np.empty(4)
    xe = np.empty(4)
    g0 = np.empty(N_GUARDS)
    g1 = np.empty(N_GUARDS)
    gt = np.empty(N_GUARDS)
    n_int = sched_t.shape[0] - 1
    k_int = 0
    need_f = True
    while True:
        if t >= t_end:
            return DONE, t, h, n_log, n_samp
        if n_log + 2 > cap:
            return LOG_FULL, t, h, n_log, n_samp
        while k_int < n_int and t >= sched_t[k_int + 1]:
            k_int += 1
            # The amplitude may jump here: f and the guards at t change.
            need_f = True
        c = sched_c[k_int]
        gate = float(ds[2] * ds[3])
        mode, sigma = ds[0], ds[1]
        if need_f:
            _rhs(x, p, _amp(t, c) * gate, mode, sigma, K[0])
            _guards(x, p, _amp(t, c) * gate, ds, iopt, g0)
            need_f = False
        # Step size: controller's, clipped to hmax, schedule breakpoints and t_end.
        h_lim = min(hmax, t_end - t)
        if k_int < n_int:
            h_lim = min(h_lim, sched_t[k_int + 1] - t)
        hh = min(h, h_lim)
        if mode == 0:
            tc = 1.5 * _contact_time(x, K[0], p[7])
            if tc < hh:
                hh = max(tc, 1e-9)
        rejected = False
        while True:
            if hh < 1e-14 * max(1.0, abs(t)):
                return STEP_TOO_SMALL, t, h, n_log, n_samp
            _step(t, x, hh, p, c, gate, mode, sigma, K, xs, xnew)
            _rhs(xnew, p, _amp(t + hh, c) * gate, mode, sigma, K[12])
            err = _error_norm(K, hh, x, xnew, rtol, atol)
            if err < 1.0:
                fac = _MAX_FACTOR if err == 0.0 else min(_MAX_FACTOR, _SAFETY * err ** (-1.0 / 8.0))
                if rejected:
                    fac = min(1.0, fac)
                h_next = hh * fac
                break
            counters[1] += 1
            hh *= max(_MIN_FACTOR, _SAFETY * err ** (-1.0 / 8.0))
            rejected = True
        counters[0] += 1
        if not (math.isfinite(xnew[0]) and math.isfinite(xnew[1])
                and math.isfinite(xnew[2]) and math.isfinite(xnew[3])):
            return NONFINITE, t, h, n_log, n_samp
        # A step cut short by a breakpoint or t_end says nothing against the
        # controller's size: keep it.
        if hh == h_lim and not rejected:
            h_next = max(h_next, h)
        # Events: earliest guard to turn negative inside (0, hh], located on
        # the interpolant, then the state there from a fresh step of that length.
        _guards(xnew, p, _amp(t + hh, c) * gate, ds, iopt, g1)
        # A guard may dip below zero and come back inside one step (the bell
        # turning just past the zone edge, a grazing clapper): where its rate
        # goes from falling to rising, look at its minimum too.
        fired = False
        for i in range(N_GUARDS):
            if g1[i] < 0.0:
                fired = True
            elif armed[i] == 1 and g0[i] > 0.0 and _gdot(x, ds, i) < 0.0 \
                    and _gdot(xnew, ds, i) > 0.0:
                fired = True
        dense = False
        if fired or (n_samp < ns_cap and samp_t[n_samp] <= t + hh):
            _dense_prepare(t, x, xnew, hh, p, c, gate, mode, sigma, K, xs, F)
            dense = True
        best = -1
        tau_best = hh
        for i in range(N_GUARDS):
            hi = hh
            ghi = g1[i]
            lo = 0.0
            glo = g0[i]
            if not g1[i] < 0.0:
                if not (fired and armed[i] == 1 and g0[i] > 0.0 and _gdot(x, ds, i) < 0.0
                        and _gdot(xnew, ds, i) > 0.0):
                    continue
                # Minimum of the guard: root of its rate, by bisection.
                a, b = 0.0, hh
                for _ in range(60):
                    m = 0.5 * (a + b)
                    _dense_eval(F, x, m / hh, xt)
                    if _gdot(xt, ds, i) < 0.0:
                        a = m
                    else:
                        b = m
                    if b - a <= ttol:
                        break
                gm = _guard_at(b, i, t, hh, x, F, p, c, gate, ds, iopt, xt, gt)
                if not gm < 0.0:
                    continue
                hi = b
                ghi = gm
            elif armed[i] == 0 or not glo > 0.0:
                # The guard sat at its zero at the step start (it just fired,
                # or started there): find where it is positive first.
                lo = -1.0
                tau = hh
                for _ in range(60):
                    tau *= 0.5
                    gv = _guard_at(tau, i, t, hh, x, F, p, c, gate, ds, iopt, xt, gt)
                    if gv > 0.0:
                        lo = tau
                        glo = gv
                        break
                if lo < 0.0:
                    # Negative from the very start: the event is at t.
                    best = i
                    tau_best = 0.0
                    continue
            if lo >= tau_best:
                continue
            # Illinois (regula falsi with halving of the stale end).
            side = 0
            for _ in range(200):
                if hi - lo <= ttol:
                    break
                tau = (lo * ghi - hi * glo) / (ghi - glo)
                if not (lo < tau < hi):
                    tau = 0.5 * (lo + hi)
                gv = _guard_at(tau, i, t, hh, x, F, p, c, gate, ds, iopt, xt, gt)
                if gv < 0.0:
                    hi = tau
                    ghi = gv
                    if side == -1:
                        glo *= 0.5
                    side = -1
                elif gv > 0.0:
                    lo = tau
                    glo = gv
                    if side == 1:
                        ghi *= 0.5
                    side = 1
                else:
                    hi = tau
                    break
            if hi < tau_best or best < 0:
                tau_best = hi
                best = i
        if best >= 0:
            if tau_best < hh:
                if tau_best == 0.0:
                    for j in range(4):
                        xnew[j] = x[j]
                else:
                    for j in range(4):
                        Kr[0, j] = K[0, j]
                    _step(t, x, tau_best, p, c, gate, mode, sigma, Kr, xs, xnew)
            t_new = t + tau_best
        else:
            t_new = t + hh
        # Samples in (t, t_new], from the interpolant.
        while dense and n_samp < ns_cap and samp_t[n_samp] <= t_new:
            _dense_eval(F, x, (samp_t[n_samp] - t) / hh, xt)
            for j in range(4):
                samp_x[n_samp, j] = xt[j]
            n_samp += 1
        for j in range(4):
            x[j] = xnew[j]
        t = t_new
        if best < 0:
            for j in range(4):
                K[0, j] = K[12, j]
            for i in range(N_GUARDS):
                g0[i] = g1[i]
                if g1[i] > 0.0:
                    armed[i] = 1
            h = h_next
            continue
        # A discrete transition at (t, x).
        h = max(h_next, 1e-6) if tau_best > 0.0 else h
        need_f = True
        for j in range(4):
            xe[j] = x[j]
        kind = -1
        side = 0
        ed = 0.0
        if best == G_IMPACT_P or best == G_IMPACT_M:
            side = 1 if best == G_IMPACT_P else -1
            xp = G.impact(x, p)
            ed = xp[4]
            for j in range(4):
                xe[j] = xp[j]
            kind = IMPACT
            if abs(xe[3] - xe[2]) < stick_speed:
                xq = G.plastic(x, p)
                for j in range(4):
                    xt[j] = xq[j]
                # Project onto the contact manifold so the stuck phase starts on it.
                xt[1] = xt[0] + side * p[7]
                if _lam(xt, p, _amp(t, c) * gate, side) > 0.0:
                    kind = STICK
                    ed = xq[4]
                    for j in range(4):
                        xe[j] = xt[j]
                    ds[0] = 1
                    ds[1] = side
        elif best == G_RELEASE:
            kind = RELEASE
            side = ds[1]
            ds[0] = 0
        elif best == G_ZONE:
            if ds[2] == 1:
                kind = ZONE_EXIT
                ds[2] = 0
            else:
                kind = ZONE_ENTER
                ds[2] = 1
                ds[3] = _sgn(x[2])
            side = 1 if x[0] > 0.0 else -1
        elif best == G_BELL_DIR:
            kind = MOTOR_REVERSE if ds[2] == 1 else BELL_TURN
            ds[3] = -ds[3]
            side = ds[3]
        elif best == G_CLAPPER_ZERO:
            kind = CLAPPER_ZERO
            ds[4] = -ds[4]
            side = ds[4]
        else:
            kind = CLAPPER_TURN
            ds[5] = -ds[5]
            side = ds[5]
        _log(log_t, log_kind, log_side, log_xb, log_xa, log_ed, n_log, t, kind, side, x, xe, ed)
        n_log += 1
        for j in range(4):
            x[j] = xe[j]
        if kind == IMPACT or kind == STICK:
            # Velocities jumped: the direction trackers follow them (a sign
            # change through an impact is not a turning point).
            if x[2] != 0.0:
                ds[3] = _sgn(x[2])
            if x[3] != 0.0:
                ds[5] = _sgn(x[3])
        # Re-arm: the guard that fired (and any other at zero) waits to turn positive.
        _guards(x, p, _amp(t, c) * float(ds[2] * ds[3]), ds, iopt, g0)
        for i in range(N_GUARDS):
            armed[i] = 1 if g0[i] > 0.0 and i != best else 0
        # Bound on events per second of model time.
        if t - counters[2] >= 1.0:
            counters[2] = int(t)
            counters[3] = 0
        counters[3] += 1
        if counters[3] > max_rate:
            return EVENT_RATE, t, h, n_log, n_samp
