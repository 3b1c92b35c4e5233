"""Independent reference simulator of the yoke-bell-clapper model (scipy).

A plain ``scipy.integrate.solve_ivp`` implementation of the hybrid model of
the model reference (``docs/model.rst``), written directly from its equations.  It deliberately
does **not** import ``bellopt``: tests use it to validate the fast compiled
simulator, and benchmarks use it as the speed baseline.

Hybrid rules (shared with the fast simulator):

* free flight while ``|r| < alpha`` with ``r = phi2 - phi1``; impact on side
  ``+1`` when the guard ``alpha - r`` crosses zero downwards, on side ``-1``
  when ``alpha + r`` does;
* motor ``M_t = A(t) s cos(7.5 phi1)`` inside the zone ``|phi1| <= pi/15``.
  ``s`` (direction of motion) and the zone membership are discrete states,
  switched by terminal events (``w1 = 0``, ``|phi1| = pi/15``).  Initially
  ``s = sgn(w1)``; if ``w1 == 0``, ``s`` is the sign of the bell's
  acceleration computed with ``s = +1`` (``+1`` if that is zero too).
  Because an impact makes ``w1`` jump, ``s`` is reset to ``sgn(w1)`` after
  every impact or stick (kept if ``w1`` is exactly zero);
* impact map: ``(w2-w1)+ = -sqrt(k) (w2-w1)-``, ``H`` about o1 conserved;
* sticking if ``|(w2-w1)+| < stick_speed`` and the contact force of the stuck
  dynamics at the plastic state is positive; release (state unchanged) when
  the contact force crosses zero downwards;
* a callable amplitude is assumed non-smooth at ``t = 120 s`` (the quadratic
  launch), which is made a segment boundary.
"""
import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

REFERENCE_BELL = dict(M=2633.0, m=57.4, B_b=1375.0, B_c=45.15, L=0.236, l=0.739,
                      l_c=-0.1, alpha=math.radians(30.65), D_c=4.539, D_b=26.68,
                      k=0.05, g=9.81)

ZONE = math.pi / 15.0     # motor zone half-width (12 deg)
LAUNCH_END = 120.0        # the launch amplitude is non-smooth here


class _Model:
    """Constants of the model for one yoke offset ``lr`` (``L_r``, ``l_cr``, ``B_br``)."""

    def __init__(self, params, lr):
        p = dict(REFERENCE_BELL, **params)
        M, m, L = p["M"], p["m"], p["L"]
        L_r, l_cr = L - lr, p["l_c"] - lr
        B_br = (p["B_b"] - M * L ** 2) + M * L_r ** 2
        self.alpha, self.k, self.l = p["alpha"], p["k"], p["l"]
        self.D_b, self.D_c, self.B_c = p["D_b"], p["D_c"], p["B_c"]
        self.J1 = B_br + m * l_cr ** 2            # M11
        self.c = m * l_cr * p["l"]                # M12 = c cos(r)
        self.G1 = (M * L_r + m * l_cr) * p["g"]   # gravity torque factor, bell
        self.G2 = m * p["g"] * p["l"]             # gravity torque factor, clapper

    def forces(self, phi1, phi2, w1, w2, Mt):
        """Generalised forces ``F1, F2`` (everything except inertia)."""
        r = phi2 - phi1
        sr = math.sin(r)
        F1 = (Mt + self.c * w2 * w2 * sr - self.G1 * math.sin(phi1)
              - self.D_b * w1 + self.D_c * (w2 - w1))
        F2 = -self.c * w1 * w1 * sr - self.G2 * math.sin(phi2) - self.D_c * (w2 - w1)
        return F1, F2

    def free_acc(self, phi1, phi2, w1, w2, Mt):
        """Solve ``Mq @ [phi1'', phi2''] = [F1, F2]`` (2x2, Cramer's rule)."""
        F1, F2 = self.forces(phi1, phi2, w1, w2, Mt)
        M12 = self.c * math.cos(phi2 - phi1)
        det = self.J1 * self.B_c - M12 * M12
        return (self.B_c * F1 - M12 * F2) / det, (self.J1 * F2 - M12 * F1) / det

    def stuck_acc(self, phi1, w, Mt, side):
        """Common acceleration ``a`` and contact force ``lambda`` when stuck on ``side``."""
        r = side * self.alpha
        F1, F2 = self.forces(phi1, phi1 + r, w, w, Mt)
        M12 = self.c * math.cos(r)
        a = (F1 + F2) / (self.J1 + 2.0 * M12 + self.B_c)
        return a, side * ((self.J1 + M12) * a - F1)

    def momentum_coeffs(self, r):
        """``a1, a2`` with ``H = a1 w1 + a2 w2``."""
        M12 = self.c * math.cos(r)
        return self.J1 + M12, M12 + self.B_c

    def kinetic(self, x):
        phi1, phi2, w1, w2 = x
        return (0.5 * self.J1 * w1 ** 2 + 0.5 * self.B_c * w2 ** 2
                + self.c * math.cos(phi2 - phi1) * w1 * w2)

    def potential(self, x):
        return -self.G1 * math.cos(x[0]) - self.G2 * math.cos(x[1])


def mechanical_energy(x, params=REFERENCE_BELL, lr=0.0):
    """Kinetic and potential energy ``(T, V)`` of state ``x``.

    Parameters
    ----------
    x : sequence of 4 floats
        ``(phi1, phi2, w1, w2)``.
    params : dict
        Bell parameters (missing keys taken from `REFERENCE_BELL`).
    lr : float
        Yoke offset.

    Returns
    -------
    tuple of float
        ``(T, V)`` in joules.
    """
    model = _Model(params, lr)
    return model.kinetic(x), model.potential(x)


def angular_momentum(x, params=REFERENCE_BELL, lr=0.0):
    """Angular momentum ``H`` about o1 (the quantity conserved at impacts)."""
    a1, a2 = _Model(params, lr).momentum_coeffs(x[1] - x[0])
    return a1 * x[2] + a2 * x[3]


def quadratic_launch(T, lr, D1=200.0, D2=24000.0):
    """Reference launch ``A(t)`` of docs/model.rst, 'Launch procedures' (``A = T`` after 120 s)."""
    def A(t):
        if t > LAUNCH_END:
            return T
        return T * (1.0 + (T * abs(lr) / D1 - T * abs(lr) * t / D2) ** 2)
    return A


def _event(fun, direction):
    fun.terminal, fun.direction = True, direction
    return fun


def _leaving_guard(g, direction, t0, y0, f0):
    """Replace a guard that is zero at the restart point ``(t0, y0)``.

    ``solve_ivp`` locates a root with ``brentq`` on ``[t_old, t_new]``; if the
    guard is zero at ``t_old = t0`` it returns ``t0`` even when the real
    crossing (e.g. the next bounce of a Zeno cascade) lies inside the first
    step.  The returned guard ``(g - g(t0)) / (t - t0)`` has the same sign as
    ``g - g(t0)`` for ``t > t0`` and the value ``dg/dt(t0)`` at ``t0``, where
    the motion leaves the surface (if it does not, a tiny value on the
    leaving side is used), so only a genuine re-crossing fires.  A quotient
    that is exactly zero (e.g. ``w1`` staying 0 at an equilibrium) counts as
    not crossed.

    Parameters
    ----------
    g : callable
        Guard ``g(t, y)``, affine in ``y``.
    direction : float
        Crossing direction that fires the event.
    t0, y0 : float, ndarray
        Restart point.
    f0 : ndarray
        Right-hand side at the restart point.
    """
    g0 = g(t0, y0)
    slope = g(t0, y0 + f0) - g0              # = dg/dt since g is affine in y
    bias = -direction * 1e-300               # an exact 0 counts as not crossed
    if slope * direction >= 0.0:
        slope = bias

    def h(t, y):
        return slope if t == t0 else (g(t, y) - g0) / (t - t0) + bias
    return _event(h, direction)


def _crossed(event, t, y):
    """Whether ``event`` is past its zero in its firing direction at ``(t, y)``."""
    return event(t, y) * event.direction > 0.0


def _segment(rhs, t0, t_stop, y0, events, minima, rtol, atol):
    """Integrate one smooth segment up to its first event.

    ``solve_ivp`` only compares the signs of the guards at the ends of each
    step, so a guard that crosses and re-crosses inside one step is missed.
    Two such cases are repaired here on the dense output: a bounce (an impact
    guard negative at its minimum, watched by the non-terminal events
    `minima`) and a short excursion across a zone edge (always enclosing a
    turning point ``w1 = 0``, which is a terminal event, so the zone state
    is checked at the end of the segment).

    Parameters
    ----------
    rhs : callable
        Right-hand side ``rhs(t, y)``.
    t0, t_stop : float
        Start and latest end of the segment.
    y0 : ndarray
        State at `t0`.
    events : list of callable
        Terminal events (guards), with ``direction`` attributes.
    minima : dict
        ``{index in events: f(t, y)}``: ``f`` crosses zero upwards at a
        minimum of that guard.
    rtol, atol : float
        Tolerances of DOP853.

    Returns
    -------
    t : float
        End of the segment.
    y : ndarray
        State at `t`.
    index : int or None
        Index in `events` of the event that ended the segment (None: `t_stop`).
    sol : OdeSolution
        The segment's dense output.
    """
    watch = list(minima)
    extra = [_event(minima[j], 1) for j in watch]
    for ev in extra:
        ev.terminal = False
    sol = solve_ivp(rhs, (t0, t_stop), y0, method="DOP853", rtol=rtol, atol=atol,
                    events=events + extra, dense_output=True)
    if sol.status < 0:
        raise RuntimeError(f"solve_ivp failed at t={sol.t[-1]}: {sol.message}")
    fired = [i for i in range(len(events)) if len(sol.t_events[i])]
    if fired:
        index = fired[0]
        t, y = float(sol.t_events[index][0]), sol.y_events[index][0]
    else:
        index, t, y = None, float(sol.t[-1]), sol.y[:, -1]

    missed = []                                 # (time already past it, event index)
    for k, j in enumerate(watch):
        for tm, ym in zip(sol.t_events[len(events) + k], sol.y_events[len(events) + k]):
            if tm > t0 and _crossed(events[j], tm, ym):
                missed.append((float(tm), j))
                break
    for j, ev in enumerate(events):             # e.g. a zone edge crossed twice
        if j != index and _crossed(ev, t, y):
            missed.append((t, j))
    if missed:
        tc, index = min(missed)
        ta = sol.t[np.searchsorted(sol.t, tc) - 1]   # start of the step holding tc
        t = brentq(lambda tt: events[index](tt, sol.sol(tt)), ta, tc,
                   xtol=4 * np.finfo(float).eps, rtol=4 * np.finfo(float).eps)
        y = sol.sol(t)
    return t, y, index, sol.sol


def _sign(v):
    return 1.0 if v >= 0.0 else -1.0


def simulate_scipy(t_end, *, params=REFERENCE_BELL, lr=0.0, amplitude=229.6,
                   x0=(0.0, 0.0, 0.0, 0.0), rtol=1e-10, atol=1e-12,
                   stick_speed=1e-4, max_events=1_000_000, sample_t=None, zone=None,
                   wavenumber=7.5):
    """Simulate the hybrid yoke-bell-clapper model with ``solve_ivp(DOP853)``.

    Parameters
    ----------
    t_end : float
        Final time in seconds (the simulation starts at ``t = 0``).
    params : dict, optional
        Bell parameters (keys of `REFERENCE_BELL`; missing keys default to it).
    lr : float, optional
        Yoke offset ``l_r`` in metres.
    amplitude : float or callable, optional
        Motor amplitude ``A`` in N m, or a function ``A(t)``.  A callable is
        assumed non-smooth at ``t = 120 s``, which becomes a segment boundary.
    x0 : sequence of 4 floats, optional
        Initial state ``(phi1, phi2, w1, w2)``, free flight (``|r| <= alpha``).
    rtol, atol : float, optional
        Tolerances of the integrator.
    stick_speed : float, optional
        Post-impact relative speed below which sticking is tested.
    max_events : int, optional
        Maximum number of events of any kind (impacts, sticks, releases,
        zone crossings, direction flips).
    sample_t : array_like, optional
        Sorted times at which to sample the bell's angle ``phi1`` (dense output).
    zone : float, optional
        Half-width of the motor zone, rad (default `ZONE`, 12 degrees).
    wavenumber : float, optional
        The motor's profile is ``cos(wavenumber phi1)`` inside the zone, 1/rad.

    Returns
    -------
    dict
        ``impacts`` (list of ``{t, side, x_before, x_after, energy_dissipated}``),
        ``sticks`` (``{t, side, x_before, x_after}``), ``releases``
        (``{t, side, x}``), ``n_segments``, ``n_events``, ``final_state``
        (4-tuple), ``t`` (final time) and, with `sample_t`, ``samples`` (``phi1``
        at those times; NaN past the end).

    Raises
    ------
    RuntimeError
        If more than `max_events` events happen or the integrator fails.
    """
    mdl = _Model(params, lr)
    ZONE = globals()["ZONE"] if zone is None else float(zone)  # noqa: N806 (the module's name)
    kw = float(wavenumber)
    alpha, sqrt_k = mdl.alpha, math.sqrt(mdl.k)
    A = amplitude if callable(amplitude) else (lambda t, _a=float(amplitude): _a)
    stops = [LAUNCH_END] if callable(amplitude) and 0.0 < LAUNCH_END < t_end else []
    stops.append(float(t_end))

    x = tuple(float(v) for v in x0)
    if abs(x[1] - x[0]) > alpha:
        raise ValueError("initial state penetrates the bell (|phi2 - phi1| > alpha)")
    t = 0.0
    inside = abs(x[0]) <= ZONE      # discrete zone state
    side = 0                        # 0: free flight, +-1: stuck on that side
    if x[2] != 0.0:
        s = _sign(x[2])
    else:                           # at rest: sgn(0) := sign of the acceleration with s = +1
        Mt = A(0.0) * math.cos(kw * x[0]) if inside else 0.0
        s = _sign(mdl.free_acc(*x, Mt)[0])

    impacts, sticks, releases = [], [], []
    n_segments = n_events = 0
    samp = None if sample_t is None else np.asarray(sample_t, dtype=float)
    samples = None if samp is None else np.full(len(samp), np.nan)
    restart = "flip" if x[2] == 0.0 else None   # name of the guard that is zero at t

    def torque(tt, phi1):
        return A(tt) * s * math.cos(kw * phi1) if inside else 0.0

    def free_rhs(tt, y):
        a1, a2 = mdl.free_acc(y[0], y[1], y[2], y[3], torque(tt, y[0]))
        return [y[2], y[3], a1, a2]

    def stuck_rhs(tt, y):
        return [y[1], mdl.stuck_acc(y[0], y[1], torque(tt, y[0]), side)[0]]

    def contact_force(tt, y):
        return mdl.stuck_acc(y[0], y[1], torque(tt, y[0]), side)[1]

    while t < t_end:
        t_stop = min(v for v in stops if v > t)
        # Guards as name -> (g(t, y), direction).  Each direction points away
        # from the current discrete state (zone, s, mode).
        guards = {}
        if inside:
            guards["zone+"] = (lambda tt, y: y[0] - ZONE, 1)
            guards["zone-"] = (lambda tt, y: y[0] + ZONE, -1)
        elif x[0] > 0.0:
            guards["zone+"] = (lambda tt, y: y[0] - ZONE, -1)
        else:
            guards["zone-"] = (lambda tt, y: y[0] + ZONE, 1)
        if side == 0:
            rhs, y0 = free_rhs, np.array(x)
            guards["flip"] = (lambda tt, y: y[2], -s)
            guards["impact+"] = (lambda tt, y: alpha - (y[1] - y[0]), -1)
            guards["impact-"] = (lambda tt, y: alpha + (y[1] - y[0]), -1)
        else:
            rhs, y0 = stuck_rhs, np.array([x[0], x[2]])
            guards["flip"] = (lambda tt, y: y[1], -s)
            guards["release"] = (contact_force, -1)
        names = list(guards)
        events = [_leaving_guard(g, d, t, y0, np.array(rhs(t, y0))) if name == restart
                  else _event(g, d) for name, (g, d) in guards.items()]
        # Minima of the impact guards (turning points of r), to catch a bounce
        # that starts and ends inside one step.
        minima = {} if side else {names.index("impact+"): lambda tt, y: y[2] - y[3],
                                  names.index("impact-"): lambda tt, y: y[3] - y[2]}

        t_seg = t
        t, y, i, dense = _segment(rhs, t, t_stop, y0, events, minima, rtol, atol)
        if samp is not None:
            j0, j1 = np.searchsorted(samp, [t_seg, t], side="left")
            if j1 > j0:
                samples[j0:j1] = dense(samp[j0:j1])[0]
        n_segments += 1
        if side == 0:
            x = tuple(float(v) for v in y)
        else:
            x = (float(y[0]), float(y[0]) + side * alpha, float(y[1]), float(y[1]))
        if i is None:                               # the 120 s boundary or the end
            restart = None
            continue

        n_events += 1
        if n_events > max_events:
            raise RuntimeError(f"more than max_events={max_events} events (t={t})")
        restart = names[i]
        if restart.startswith("zone"):
            inside = not inside
        elif restart == "flip":
            s = -s
        elif restart == "release":                  # state unchanged
            releases.append(dict(t=t, side=side, x=x))
            restart = "impact+" if side > 0 else "impact-"
            side = 0
        else:                                       # impact on side sigma
            sigma = 1 if restart == "impact+" else -1
            phi1, phi2, w1, w2 = x
            a1, a2 = mdl.momentum_coeffs(phi2 - phi1)
            H = a1 * w1 + a2 * w2
            u = -sqrt_k * (w2 - w1)
            w1n = (H - a2 * u) / (a1 + a2)
            x_after = (phi1, phi2, w1n, w1n + u)
            if abs(u) < stick_speed:
                w = H / (a1 + a2)
                s_plastic = _sign(w) if w != 0.0 else s
                Mt = A(t) * s_plastic * math.cos(kw * phi1) if inside else 0.0
                if mdl.stuck_acc(phi1, w, Mt, sigma)[1] > 0.0:
                    side, x_after = sigma, (phi1, phi2, w, w)
                    sticks.append(dict(t=t, side=sigma, x_before=x, x_after=x_after))
            if side == 0:
                impacts.append(dict(t=t, side=sigma, x_before=x, x_after=x_after,
                                    energy_dissipated=mdl.kinetic(x) - mdl.kinetic(x_after)))
            x = x_after
            if x[2] != 0.0:                         # w1 may jump across zero
                s = _sign(x[2])

    out = dict(impacts=impacts, sticks=sticks, releases=releases,
               n_segments=n_segments, n_events=n_events, final_state=x, t=t)
    if samp is not None:
        samples[samp == t] = x[0]
        out["samples"] = samples
    return out


def bearing_loads(x, *, params=REFERENCE_BELL, lr=0.0, Mt=0.0, side=0):
    """Force ``(H, V)`` of the bearings on the tower at state ``x``, N.

    Written from Newton's second law for the two centres of mass (not from the
    Lagrangian's momentum): bell's at ``L_r e(phi1)``, clapper's at
    ``l_cr e(phi1) + l e(phi2)`` with ``e(phi) = (sin phi, -cos phi)``. ``H`` is
    positive towards ``+x`` (the side of ``phi1 > 0``), ``V`` downwards.

    Parameters
    ----------
    x : sequence of 4 floats
        ``(phi1, phi2, w1, w2)``.
    params : dict
        Bell parameters.
    lr : float
        Yoke offset.
    Mt : float
        Motor torque at ``x``, N m.
    side : int
        0 in free flight, else the side the clapper is stuck on.
    """
    p = dict(REFERENCE_BELL, **params)
    mdl = _Model(params, lr)
    phi1, phi2, w1, w2 = x
    if side:
        a1, _ = mdl.stuck_acc(phi1, w1, Mt, side)
        a2 = a1
    else:
        a1, a2 = mdl.free_acc(phi1, phi2, w1, w2, Mt)

    def acc(radius, phi, w, a):
        # second derivative of radius * (sin phi, -cos phi)
        return (radius * (math.cos(phi) * a - math.sin(phi) * w * w),
                radius * (math.sin(phi) * a + math.cos(phi) * w * w))

    M, m = p["M"], p["m"]
    ab = acc(p["L"] - lr, phi1, w1, a1)
    ac1 = acc(p["l_c"] - lr, phi1, w1, a1)
    ac2 = acc(p["l"], phi2, w2, a2)
    fx = M * ab[0] + m * (ac1[0] + ac2[0])           # bearing force on the bodies, x
    fy = M * ab[1] + m * (ac1[1] + ac2[1]) + (M + m) * p["g"]
    return -fx, fy


def linear_momentum(x, *, params=REFERENCE_BELL, lr=0.0):
    """Total linear momentum ``(p_x, p_y)`` of bell and clapper at ``x``, kg m/s."""
    p = dict(REFERENCE_BELL, **params)
    phi1, phi2, w1, w2 = x
    r1 = p["M"] * (p["L"] - lr) + p["m"] * (p["l_c"] - lr)
    return (r1 * math.cos(phi1) * w1 + p["m"] * p["l"] * math.cos(phi2) * w2,
            r1 * math.sin(phi1) * w1 + p["m"] * p["l"] * math.sin(phi2) * w2)
