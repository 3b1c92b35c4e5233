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

ZONE = math.pi / 15
INACTIVE = 1.0

# DOP853 (Hairer), coefficients as in scipy.integrate._ivp.dop853_coefficients.
_C = np.array([0.0, 0.526001519587677318785587544488e-01, 0.789002279381515978178381316732e-01,
               0.118350341907227396726757197510, 0.281649658092772603273242802490,
               0.333333333333333333333333333333, 0.25, 0.307692307692307692307692307692,
               0.651282051282051282051282051282, 0.6, 0.857142857142857142857142857142, 1.0])
_A = np.zeros((12, 12))
_A[1, 0] = 5.26001519587677318785587544488e-2
_A[2, :2] = [1.97250569845378994544595329183e-2, 5.91751709536136983633785987549e-2]
_A[3, [0, 2]] = [2.95875854768068491816892993775e-2, 8.87627564304205475450678981324e-2]
_A[4, [0, 2, 3]] = [2.41365134159266685502369798665e-1, -8.84549479328286085344864962717e-1,
                    9.24834003261792003115737966543e-1]
_A[5, [0, 3, 4]] = [3.7037037037037037037037037037e-2, 1.70828608729473871279604482173e-1,
                    1.25467687566822425016691814123e-1]
_A[6, [0, 3, 4, 5]] = [3.7109375e-2, 1.70252211019544039314978060272e-1,
                       6.02165389804559606850219397283e-2, -1.7578125e-2]
_A[7, [0, 3, 4, 5, 6]] = [3.70920001185047927108779319836e-2, 1.70383925712239993810214054705e-1,
                          1.07262030446373284651809199168e-1, -1.53194377486244017527936158236e-2,
                          8.27378916381402288758473766002e-3]
_A[8, [0, 3, 4, 5, 6, 7]] = [6.24110958716075717114429577812e-1, -3.36089262944694129406857109825,
                             -8.68219346841726006818189891453e-1, 2.75920996994467083049415600797e1,
                             2.01540675504778934086186788979e1, -4.34898841810699588477366255144e1]
_A[9, [0, 3, 4, 5, 6, 7, 8]] = [4.77662536438264365890433908527e-1, -2.48811461997166764192642586468,
                                -5.90290826836842996371446475743e-1, 2.12300514481811942347288949897e1,
                                1.52792336328824235832596922938e1, -3.32882109689848629194453265587e1,
                                -2.03312017085086261358222928593e-2]
_A[10, [0, 3, 4, 5, 6, 7, 8, 9]] = [
    -9.3714243008598732571704021658e-1, 5.18637242884406370830023853209,
    1.09143734899672957818500254654, -8.14978701074692612513997267357,
    -1.85200656599969598641566180701e1, 2.27394870993505042818970056734e1,
    2.49360555267965238987089396762, -3.0467644718982195003823669022]
_A[11, [0, 3, 4, 5, 6, 7, 8, 9, 10]] = [
    2.27331014751653820792359768449, -1.05344954667372501984066689879e1,
    -2.00087205822486249909675718444, -1.79589318631187989172765950534e1,
    2.79488845294199600508499808837e1, -2.85899827713502369474065508674,
    -8.87285693353062954433549289258, 1.23605671757943030647266201528e1,
    6.43392746015763530355970484046e-1]
_B = np.array([5.42937341165687622380535766363e-2, 0.0, 0.0, 0.0, 0.0,
               4.45031289275240888144113950566, 1.89151789931450038304281599044,
               -5.8012039600105847814672114227, 3.1116436695781989440891606237e-1,
               -1.52160949662516078556178806805e-1, 2.01365400804030348374776537501e-1,
               4.47106157277725905176885569043e-2])
_E3 = np.zeros(13)
_E3[:12] = _B
_E3[0] -= 0.244094488188976377952755905512
_E3[8] -= 0.733846688281611857341361741547
_E3[11] -= 0.220588235294117647058823529412e-1
_E5 = np.zeros(13)
_E5[[0, 5, 6, 7, 8, 9, 10, 11]] = [
    0.1312004499419488073250102996e-1, -0.1225156446376204440720569753e1,
    -0.4957589496572501915214079952, 0.1664377182454986536961530415e1,
    -0.3503288487499736816886487290, 0.3341791187130174790297318841,
    0.8192320648511571246570742613e-1, -0.2235530786388629525884427845e-1]

# Dense output (7th order): three extra stages and the D matrix.
_C_EXTRA = np.array([0.1, 0.2, 0.777777777777777777777777777778])
_A_EXTRA = np.zeros((3, 16))
_A_EXTRA[0, [0, 6, 7, 8, 9, 10, 11, 12]] = [
    5.61675022830479523392909219681e-2, 2.53500210216624811088794765333e-1,
    -2.46239037470802489917441475441e-1, -1.24191423263816360469010140626e-1,
    1.5329179827876569731206322685e-1, 8.20105229563468988491666602057e-3,
    7.56789766054569976138603589584e-3, -8.298e-3]
_A_EXTRA[1, [0, 5, 6, 7, 10, 11, 12, 13]] = [
    3.18346481635021405060768473261e-2, 2.83009096723667755288322961402e-2,
    5.35419883074385676223797384372e-2, -5.49237485713909884646569340306e-2,
    -1.08347328697249322858509316994e-4, 3.82571090835658412954920192323e-4,
    -3.40465008687404560802977114492e-4, 1.41312443674632500278074618366e-1]
_A_EXTRA[2, [0, 5, 6, 7, 8, 12, 13, 14]] = [
    -4.28896301583791923408573538692e-1, -4.69762141536116384314449447206,
    7.68342119606259904184240953878, 4.06898981839711007970213554331,
    3.56727187455281109270669543021e-1, -1.39902416515901462129418009734e-3,
    2.9475147891527723389556272149, -9.15095847217987001081870187138]
_D = np.zeros((4, 16))
_D[0, [0, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15]] = [
    -0.84289382761090128651353491142e+1, 0.56671495351937776962531783590,
    -0.30689499459498916912797304727e+1, 0.23846676565120698287728149680e+1,
    0.21170345824450282767155149946e+1, -0.87139158377797299206789907490,
    0.22404374302607882758541771650e+1, 0.63157877876946881815570249290,
    -0.88990336451333310820698117400e-1, 0.18148505520854727256656404962e+2,
    -0.91946323924783554000451984436e+1, -0.44360363875948939664310572000e+1]
_D[1, [0, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15]] = [
    0.10427508642579134603413151009e+2, 0.24228349177525818288430175319e+3,
    0.16520045171727028198505394887e+3, -0.37454675472269020279518312152e+3,
    -0.22113666853125306036270938578e+2, 0.77334326684722638389603898808e+1,
    -0.30674084731089398182061213626e+2, -0.93321305264302278729567221706e+1,
    0.15697238121770843886131091075e+2, -0.31139403219565177677282850411e+2,
    -0.93529243588444783865713862664e+1, 0.35816841486394083752465898540e+2]
_D[2, [0, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15]] = [
    0.19985053242002433820987653617e+2, -0.38703730874935176555105901742e+3,
    -0.18917813819516756882830838328e+3, 0.52780815920542364900561016686e+3,
    -0.11573902539959630126141871134e+2, 0.68812326946963000169666922661e+1,
    -0.10006050966910838403183860980e+1, 0.77771377980534432092869265740,
    -0.27782057523535084065932004339e+1, -0.60196695231264120758267380846e+2,
    0.84320405506677161018159903784e+2, 0.11992291136182789328035130030e+2]
_D[3, [0, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15]] = [
    -0.25693933462703749003312586129e+2, -0.15418974869023643374053993627e+3,
    -0.23152937917604549567536039109e+3, 0.35763911791061412378285349910e+3,
    0.93405324183624310003907691704e+2, -0.37458323136451633156875139351e+2,
    0.10409964950896230045147246184e+3, 0.29840293426660503123344363579e+2,
    -0.43533456590011143754432175058e+2, 0.96324553959188282948394950600e+2,
    -0.39177261675615439165231486172e+2, -0.14972683625798562581422125276e+3]

# Nonzeros of the tableau, row by row (CSR), so a stage touches only what it needs.
_NZ_PTR = np.zeros(13, dtype=np.int64)
_NZ_IDX = np.array([m for i in range(12) for m in range(i) if _A[i, m] != 0.0], dtype=np.int64)
_NZ_VAL = np.array([_A[i, m] for i in range(12) for m in range(i) if _A[i, m] != 0.0])
_NZ_PTR[1:] = np.cumsum([np.count_nonzero(_A[i, :i]) for i in range(12)])

_SAFETY, _MIN_FACTOR, _MAX_FACTOR = 0.9, 0.2, 10.0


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
        for m in range(13):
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
        c = sched_c[k_int]
        gate = float(ds[2] * ds[3])
        mode, sigma = ds[0], ds[1]
        if need_f:
            _rhs(x, p, _amp(t, c) * gate, mode, sigma, K[0])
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
        _guards(x, p, _amp(t, c) * gate, ds, iopt, g0)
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
