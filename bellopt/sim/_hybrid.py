"""The hybrid automaton's guards, event location and transitions, compiled (numba).

Private part of the kernel (:mod:`bellopt.sim._kernel` drives it; the table of
transitions is :data:`bellopt.sim.events.TRANSITIONS`). An event fires when a
guard turns negative. Guards are numbered ``G_*``, event kinds follow
``EVENT_KINDS``; the discrete state ``ds`` is described in :mod:`bellopt.sim._kernel`.

Events are located on DOP853's interpolant of the accepted step (Illinois
root finding, to ``ttol``). An event that changes the dynamics cuts the step:
the kernel takes the state there from a fresh step of that length, so the
event is as accurate as the integration. A recorded passage (a turning point,
a ``phi2 = 0`` passage: :func:`observer`) changes nothing, so the step goes on
through it and its state is read off the interpolant; logging them or not
therefore leaves the trajectory unchanged, bit for bit.
"""
import math

from numba import njit

from . import _generated as G
from ._integrator import INACTIVE, amp, dense_component_d, dense_eval

# Event kinds (index into bellopt.sim.events.EVENT_KINDS).
IMPACT, STICK, RELEASE, ZONE_ENTER, ZONE_EXIT, MOTOR_REVERSE, BELL_TURN, CLAPPER_ZERO, \
    CLAPPER_TURN = range(9)
# Guards (index into the guard vector).
G_IMPACT_P, G_IMPACT_M, G_RELEASE, G_ZONE, G_BELL_DIR, G_CLAPPER_ZERO, G_CLAPPER_DIR = range(7)
N_GUARDS = 7
# Index of the motor zone's half-width (rad) in the parameter vector p: one home,
# bellopt.params.PARAM_ORDER, copied into the generated module by the code generator.
ZI = G.ZONE_INDEX


@njit(cache=True, _nrt=False)
def lam(x, p, u, sigma):
    """Contact torque of the stuck phase on side ``sigma`` (the release guard)."""
    return G.stuck_rhs(x, p, u, float(sigma))[4]


@njit(cache=True, inline='always')
def guards(x, lam_x, ds, opt, p, g):
    """All guard values at ``x`` into ``g``; ``lam_x`` is the release guard there
    (from the right-hand side's evaluation, INACTIVE in free flight)."""
    mode, zone = ds[0], ds[2]
    alpha, half = p[7], p[ZI]
    r = x[1] - x[0]
    if mode == 0:
        g[G_IMPACT_P] = alpha - r
        g[G_IMPACT_M] = alpha + r
        g[G_RELEASE] = INACTIVE
    else:
        g[G_IMPACT_P] = INACTIVE
        g[G_IMPACT_M] = INACTIVE
        g[G_RELEASE] = lam_x
    a = abs(x[0])
    g[G_ZONE] = (half - a) if zone == 1 else (a - half)
    g[G_BELL_DIR] = ds[3] * x[2] if (zone == 1 or opt.turns != 0) else INACTIVE
    g[G_CLAPPER_ZERO] = ds[4] * x[1] if opt.zero != 0 else INACTIVE
    g[G_CLAPPER_DIR] = ds[5] * x[3] if opt.turns != 0 else INACTIVE


@njit(cache=True, inline='always')
def guard(i, x, p, u, ds, opt):
    """Value of guard ``i`` alone at ``x`` (motor input ``u``), as :func:`guards` gives it."""
    if i == G_IMPACT_P:
        return p[7] - (x[1] - x[0]) if ds[0] == 0 else INACTIVE
    if i == G_IMPACT_M:
        return p[7] + (x[1] - x[0]) if ds[0] == 0 else INACTIVE
    if i == G_RELEASE:
        return lam(x, p, u, ds[1]) if ds[0] == 1 else INACTIVE
    if i == G_ZONE:
        a = abs(x[0])
        return (p[ZI] - a) if ds[2] == 1 else (a - p[ZI])
    if i == G_BELL_DIR:
        return ds[3] * x[2] if (ds[2] == 1 or opt.turns != 0) else INACTIVE
    if i == G_CLAPPER_ZERO:
        return ds[4] * x[1] if opt.zero != 0 else INACTIVE
    return ds[5] * x[3] if opt.turns != 0 else INACTIVE


@njit(cache=True, inline='always')
def gdot(x, ds, i):
    """Rate of guard ``i`` where it is simple (impacts, zone); 0 = not watched for dips."""
    if i == G_IMPACT_P and ds[0] == 0:
        return -(x[3] - x[2])
    if i == G_IMPACT_M and ds[0] == 0:
        return x[3] - x[2]
    if i == G_ZONE:
        v = x[2] if x[0] >= 0.0 else -x[2]
        return -v if ds[2] == 1 else v
    return 0.0


@njit(cache=True, _nrt=False)
def contact_time(x, f, alpha):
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
            # Only a root where the guard falls is a contact; where it rises the clapper
            # leaves (right after an impact the guard sits a rounding below zero).
            if tau > 0.0 and gd + gdd * tau < 0.0:
                best = min(best, tau)
    return best


@njit(cache=True, inline='always')
def contact_bound(x, f, alpha, h):
    """Step length allowed by the predicted contact: ``h``, or less if a contact
    is predicted within ``h / 1.5``.

    A lower bound of the quadratic model over ``[0, h]`` settles most steps
    without solving it: when it is positive no contact can come within ``h``,
    let alone ``h / 1.5``.
    """
    r = x[1] - x[0]
    lo = alpha - abs(r) - h * (abs(x[3] - x[2]) + 0.5 * h * abs(f[3] - f[2]))
    if lo > 0.0:
        return h
    tc = 1.5 * contact_time(x, f, alpha)
    return max(tc, 1e-9) if tc < h else h


@njit(cache=True, inline='always')
def _dips(i, x, xnew, ds, armed, g0):
    """Guard ``i`` was positive at the step start and its rate turns from falling to rising."""
    return armed[i] == 1 and g0[i] > 0.0 and gdot(x, ds, i) < 0.0 and gdot(xnew, ds, i) > 0.0


@njit(cache=True, inline='always')
def any_fired(x, xnew, ds, armed, g0, g1):
    """True if some guard is negative at the step end or may dip below zero inside it."""
    for i in range(N_GUARDS):
        if g1[i] < 0.0:
            return True
    # Only the impact and zone guards have a rate (gdot) and are watched for dips.
    if ds[0] == 0 and (_dips(G_IMPACT_P, x, xnew, ds, armed, g0)
                       or _dips(G_IMPACT_M, x, xnew, ds, armed, g0)):
        return True
    return _dips(G_ZONE, x, xnew, ds, armed, g0)


@njit(cache=True, inline='always')
def _guard_and_rate(s, i, x, F, ds, opt, p):
    """Guard ``i`` (any but the release guard) at the fraction ``s`` of the step on the
    interpolant and its rate there in ``s`` (d/ds of the same interpolant: the rate in
    time over the step's length); ``(INACTIVE, 0)`` where :func:`guard` gives INACTIVE.

    Only the components the guard reads are interpolated (each component is
    interpolated alone, so the values are those of the full interpolant).
    """
    if i == G_IMPACT_P or i == G_IMPACT_M:
        if ds[0] == 1:
            return INACTIVE, 0.0
        y1, d1 = dense_component_d(F, x, s, 1)
        y0, d0 = dense_component_d(F, x, s, 0)
        r = y1 - y0
        if i == G_IMPACT_P:
            return p[7] - r, -(d1 - d0)
        return p[7] + r, d1 - d0
    if i == G_ZONE:
        y, d = dense_component_d(F, x, s, 0)
        a = abs(y)
        da = d if y >= 0.0 else -d
        return ((p[ZI] - a), -da) if ds[2] == 1 else ((a - p[ZI]), da)
    if i == G_BELL_DIR:
        if not (ds[2] == 1 or opt.turns != 0):
            return INACTIVE, 0.0
        j, sg = 2, ds[3]
    elif i == G_CLAPPER_ZERO:
        if opt.zero == 0:
            return INACTIVE, 0.0
        j, sg = 1, ds[4]
    else:
        if opt.turns == 0:
            return INACTIVE, 0.0
        j, sg = 3, ds[5]
    y, d = dense_component_d(F, x, s, j)
    return sg * y, sg * d


@njit(cache=True, inline='always')
def _guard_at(tau, i, t, h, x, F, p, c, gate, ds, opt, xt):
    """Value of guard ``i`` at ``t + tau`` on the interpolant (the release guard evaluates
    the contact torque at the interpolated state, the others :func:`_guard_and_rate`)."""
    if i != G_RELEASE:
        return _guard_and_rate(tau / h, i, x, F, ds, opt, p)[0]
    dense_eval(F, x, tau / h, xt)
    return guard(i, xt, p, amp(t + tau, c) * gate, ds, opt)


@njit(cache=True, _nrt=False)
def _minimum(i, t, hh, x, F, p, c, gate, ds, opt, ttol, xt):
    """Time of guard ``i``'s minimum in the step (root of its rate, by bisection) and the value."""
    a, b = 0.0, hh
    for _ in range(60):
        m = 0.5 * (a + b)
        dense_eval(F, x, m / hh, xt)
        if gdot(xt, ds, i) < 0.0:
            a = m
        else:
            b = m
        if b - a <= ttol:
            break
    return b, _guard_at(b, i, t, hh, x, F, p, c, gate, ds, opt, xt)


@njit(cache=True, _nrt=False)
def _first_positive(i, t, hh, x, F, p, c, gate, ds, opt, xt):
    """Guard ``i`` sat at its zero at the step start (it just fired, or started
    there): a time where it is positive, by halving, and the value; ``(-1, 0)`` if none."""
    tau = hh
    for _ in range(60):
        tau *= 0.5
        gv = _guard_at(tau, i, t, hh, x, F, p, c, gate, ds, opt, xt)
        if gv > 0.0:
            return tau, gv
    return -1.0, 0.0


@njit(cache=True, _nrt=False)
def _newton(i, lo, glo, hi, ghi, hh, x, F, ds, opt, ttol, p):
    """Zero of guard ``i`` bracketed by ``[lo, hi]``, by Newton's method on the interpolant
    (the guards' rates come with it), kept inside the bracket, which every evaluation
    narrows; once a step is below ``ttol / 2`` two probes close the bracket to ``ttol``.
    Returns the bracket's upper end, where the guard is negative, as :func:`_illinois`.
    Converges in 3-5 evaluations where regula falsi takes about a dozen. It works in
    fractions of the step (the interpolant's variable), which saves two divisions per
    evaluation on the path from one to the next."""
    lo = lo / hh
    hi = hi / hh
    tol = ttol / hh
    s = (lo * ghi - hi * glo) / (ghi - glo)
    if not (lo < s < hi):
        s = 0.5 * (lo + hi)
    for _ in range(100):
        if hi - lo <= tol:
            break
        gv, gd = _guard_and_rate(s, i, x, F, ds, opt, p)
        if gv < 0.0:
            hi = s
        elif gv > 0.0:
            lo = s
        else:
            hi = s
            break
        if hi - lo <= tol:
            break
        ds_ = -gv / gd if gd != 0.0 else math.inf
        if abs(ds_) < 0.5 * tol:
            # Converged: probe just around the root so that the bracket closes to ttol.
            a = max(s - 0.5 * tol, lo)
            b = min(s + 0.5 * tol, hi)
            ga = _guard_and_rate(a, i, x, F, ds, opt, p)[0] if a > lo else 1.0
            if ga < 0.0:
                hi = a
            elif a > lo:
                lo = a
            if b < hi:
                gb = _guard_and_rate(b, i, x, F, ds, opt, p)[0]
                if gb < 0.0:
                    hi = b
                elif gb > 0.0:
                    lo = b
            s = 0.5 * (lo + hi)
            continue
        s = s + ds_
        if not (lo < s < hi):
            s = 0.5 * (lo + hi)
    return hi * hh


@njit(cache=True, _nrt=False)
def _illinois(i, lo, glo, hi, ghi, t, hh, x, F, p, c, gate, ds, opt, ttol, xt):
    """Zero of guard ``i`` bracketed by ``[lo, hi]`` (regula falsi with halving of
    the stale end); returns the bracket's upper end, where the guard is negative."""
    side = 0
    for _ in range(200):
        if hi - lo <= ttol:
            break
        tau = (lo * ghi - hi * glo) / (ghi - glo)
        if not (lo < tau < hi):
            tau = 0.5 * (lo + hi)
        gv = _guard_at(tau, i, t, hh, x, F, p, c, gate, ds, opt, xt)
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
    return hi


@njit(cache=True, inline='always')
def observer(i, ds):
    """True if guard ``i``'s transition changes no dynamics (a passage recorded for analysis)."""
    return i == G_CLAPPER_ZERO or i == G_CLAPPER_DIR or (i == G_BELL_DIR and ds[2] == 0)


@njit(cache=True, inline='always')
def _crossing(i, limit, t, hh, x, xnew, F, p, c, gate, ds, armed, g0, g1, opt, xt):
    """First time in ``(0, hh]`` at which guard ``i`` turns negative.

    Returns ``(found, tau)``: found 0 = no crossing before ``limit``, 1 =
    crossing at ``tau``, 2 = negative from the very start (``tau = 0``).
    """
    hi = hh
    ghi = g1[i]
    lo = 0.0
    glo = g0[i]
    if not g1[i] < 0.0:
        if not _dips(i, x, xnew, ds, armed, g0):
            return 0, hh
        hi, ghi = _minimum(i, t, hh, x, F, p, c, gate, ds, opt, opt.ttol, xt)
        if not ghi < 0.0:
            return 0, hh
    elif armed[i] == 0 or not glo > 0.0:
        lo, glo = _first_positive(i, t, hh, x, F, p, c, gate, ds, opt, xt)
        if lo < 0.0:
            return 2, 0.0
    if lo >= limit:
        return 0, hh
    if i == G_RELEASE:
        return 1, _illinois(i, lo, glo, hi, ghi, t, hh, x, F, p, c, gate, ds, opt, opt.ttol, xt)
    return 1, _newton(i, lo, glo, hi, ghi, hh, x, F, ds, opt, opt.ttol, p)


@njit(cache=True, inline='always')
def locate(t, hh, x, xnew, F, p, c, gate, ds, armed, g0, g1, opt, xt):
    """Earliest event that changes the dynamics inside ``(0, hh]``, on the interpolant ``F``.

    Returns ``(guard, tau)``; guard -1 if none fires. A guard may dip below
    zero and come back inside one step (the bell turning just past the zone
    edge, a grazing clapper): then its minimum is looked at too. Recorded
    passages (:func:`observer`) are left to :func:`locate_passages`.
    """
    best = -1
    tau_best = hh
    for i in range(N_GUARDS):
        # The cheap tests first: most guards are far from zero in a step that fired.
        if observer(i, ds) or not (g1[i] < 0.0 or _dips(i, x, xnew, ds, armed, g0)):
            continue
        found, tau = _crossing(i, tau_best, t, hh, x, xnew, F, p, c, gate, ds, armed, g0, g1,
                               opt, xt)
        if found == 2:
            best = i
            tau_best = 0.0
        elif found == 1 and (tau < tau_best or best < 0):
            tau_best = tau
            best = i
    return best, tau_best


@njit(cache=True, inline='always')
def locate_passages(limit, t, hh, x, xnew, F, p, c, gate, ds, armed, g0, g1, opt, xt, which,
                    when):
    """Recorded passages inside ``(0, limit]``, in time order: their guards into
    ``which``, times into ``when``; returns how many.

    They change no dynamics, so the step goes on through them; each guard
    crosses at most once per step (as every guard: a sign change over the step).
    Inlined into the kernel's run loop, as its passage logging (the cost of a call's
    arguments).
    """
    n = 0
    for i in range(N_GUARDS):
        if not (observer(i, ds) and g1[i] < 0.0):
            continue
        found, tau = _crossing(i, limit, t, hh, x, xnew, F, p, c, gate, ds, armed, g0, g1,
                               opt, xt)
        if found == 0 or tau > limit:
            continue
        k = n
        while k > 0 and when[k - 1] > tau:
            which[k] = which[k - 1]
            when[k] = when[k - 1]
            k -= 1
        which[k] = i
        when[k] = tau
        n += 1
    return n


@njit(cache=True, _nrt=False)
def _sgn(v):
    return 1 if v >= 0.0 else -1


@njit(cache=True, _nrt=False)
def transition(best, t, x, xe, p, c, gate, ds, opt):
    """Apply the transition of guard ``best`` at ``(t, x)``: the state after it
    into ``xe``, the discrete state ``ds`` updated. Returns ``(kind, side, ed)``
    (event kind, its side or new sign, energy dissipated, J)."""
    for j in range(4):
        xe[j] = x[j]
    side = 0
    ed = 0.0
    if best == G_IMPACT_P or best == G_IMPACT_M:
        side = 1 if best == G_IMPACT_P else -1
        kind = IMPACT
        xp = G.impact(x, p)
        ed = xp[4]
        for j in range(4):
            xe[j] = xp[j]
        if abs(xe[3] - xe[2]) < opt.stick_speed:
            xq = G.plastic(x, p)
            x0, x1, x2, x3 = xq[0], xq[1], xq[2], xq[3]
            # Project onto the contact manifold so the stuck phase starts on it.
            x1 = x0 + side * p[7]
            xs = (x0, x1, x2, x3)
            if G.stuck_rhs(xs, p, amp(t, c) * gate, float(side))[4] > 0.0:
                kind = STICK
                ed = xq[4]
                xe[0] = x0
                xe[1] = x1
                xe[2] = x2
                xe[3] = x3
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
    if kind == IMPACT or kind == STICK:
        # Velocities jumped: the direction trackers follow them (a sign
        # change through an impact is not a turning point).
        if xe[2] != 0.0:
            ds[3] = _sgn(xe[2])
        if xe[3] != 0.0:
            ds[5] = _sgn(xe[3])
    return kind, side, ed
