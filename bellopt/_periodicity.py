"""Compiled numeric core of :mod:`bellopt.classify` (numba).

Private: :func:`bellopt.classify.classify` is the entry. :func:`analyse` does
in one call what the classifier computes from an event log -- the window's
amplitudes, the reference events, the period search, the transient time and
the impacts of the last period -- on the log's arrays, without the copies of
the selections. Every result is computed with the same floating-point
operations, in the same order, as the NumPy formulation the classifier
documents (``tests/test_classify.py`` compares the two on simulated logs), so
the classification is the same bit for bit.

The log must be in time order (as every simulated log is): the analysed
window and the part of the run after the last impact are found by bisection.
Events of a negative kind are ignored (a caller's way to analyse a sub-log
without copying it).
"""
import math

import numpy as np
from numba import njit

__all__ = ["analyse", "lag_error", "transient", "state_distance", "amplitude_scale",
           "last_period_distances"]

_TWO_PI = 2.0 * math.pi


@njit(cache=True)
def _gt(v, m):
    """``v`` replaces the running maximum ``m`` as in NumPy's ``max`` (NaN wins)."""
    return v > m or v != v


@njit(cache=True)
def state_distance(xb, i, j):
    """Max-norm distance of states ``xb[i]`` and ``xb[j]``, angles compared modulo 2 pi."""
    m = 0.0
    for c in range(4):
        d = xb[i, c] - xb[j, c]
        if c < 2:
            d = (d + math.pi) % _TWO_PI - math.pi
        d = abs(d)
        if c == 0 or _gt(d, m):
            m = d
    return m


@njit(cache=True)
def _falling(xb, xa, i):
    return xb[i, 3] * xa[i, 3] < 0


@njit(cache=True)
def _pick(kind, lo, hi, a, b):
    """Indices ``lo <= i < hi`` with ``kind[i]`` equal to ``a`` or ``b``."""
    out = np.empty(max(hi - lo, 0), np.int64)
    m = 0
    for i in range(lo, hi):
        if kind[i] == a or kind[i] == b:
            out[m] = i
            m += 1
    return out[:m]


@njit(cache=True)
def _pattern_differs(side, xb, xa, s, n, course):
    """True if a side or course of the events ``s`` differs from the last period's."""
    N = s.shape[0]
    for i in range(N):
        r = i + n * ((N - 1 - i) // n)
        if side[s[i]] != side[s[r]]:
            return True
        if course and _falling(xb, xa, s[i]) != _falling(xb, xa, s[r]):
            return True
    return False


@njit(cache=True)
def lag_error(t, side, xb, xa, s, course, n, settled, scale, t0, t1, tol):
    """Deviation of the events ``s`` (indices, in time order) from their last period of
    ``n`` events (``classify``'s lag error; inf if the pattern or the window's coverage
    does not fit)."""
    N = s.shape[0]
    if _pattern_differs(side, xb, xa, s, n, course):
        return math.inf
    P = t[s[N - 1]] - t[s[N - 1 - n]]
    gap = t[s[0]] - t0
    g1 = t1 - t[s[N - 1]]
    if g1 > gap:
        gap = g1
    if gap > P * (1 + tol):
        return math.inf
    m = 0.0
    for i in range(N - 1):
        r = i + n * ((N - 2 - i) // n)
        e = abs((t[s[i + 1]] - t[s[i]]) - (t[s[r + 1]] - t[s[r]]))
        if i == 0 or _gt(e, m):
            m = e
    err = m / P
    if settled:
        m = 0.0
        for i in range(N):
            e = state_distance(xb, s[i], s[i + n * ((N - 1 - i) // n)])
            if i == 0 or _gt(e, m):
                m = e
        e = m / scale
        if e > err:
            err = e
    return err


@njit(cache=True)
def _find_period(t, side, xb, xa, s, course, settled, scale, t0, t1, tol, max_n):
    """Smallest ``n`` with a repeating pattern: ``(n, error, n_tested)``, ``n = 0`` if none
    (then ``error`` is the smallest one tested, NaN if none was)."""
    best, tested = math.inf, 0
    for n in range(1, max_n + 1):
        if s.shape[0] < 3 * n + 1:
            break
        err = lag_error(t, side, xb, xa, s, course, n, settled, scale, t0, t1, tol)
        if err <= tol:
            return n, err, tested
        if err < best:
            best = err
        tested = n
    return 0, (best if tested else math.nan), tested


@njit(cache=True)
def transient(t, kind, side, xb, xa, lo, hi, a, b, course, n, lim):
    """Time of the earliest of the events of kind ``a`` or ``b`` in rows ``lo <= i < hi``
    from which every later one matches the same-phase event of the last period (side,
    course, state within ``lim``); NaN if the last one does not.

    Scans back from the end, so it reads only the tail that matches (plus one event):
    the ``q``-th event from the end has the phase of the ``(q mod n)``-th.
    """
    ref = np.empty(n, np.int64)
    q = 0
    earliest = -1
    for j in range(hi - 1, lo - 1, -1):
        if kind[j] != a and kind[j] != b:
            continue
        if q < n:
            ref[q] = j
        r = ref[q % n]
        ok = side[j] == side[r] and state_distance(xb, j, r) <= lim
        if ok and course:
            ok = _falling(xb, xa, j) == _falling(xb, xa, r)
        if not ok:
            break
        earliest = j
        q += 1
    return t[earliest] if earliest >= 0 else math.nan


@njit(cache=True)
def last_period_distances(side, xb, xa, s, n, course):
    """For each event ``s[i]`` (indices, in time order): :func:`state_distance` from the
    same-phase event of the last period of ``n`` events, inf where its side (or, with
    ``course``, its course) differs from that event's. Shape ``(len(s),)``."""
    N = s.shape[0]
    d = np.empty(N)
    for i in range(N):
        j, r = s[i], s[i + n * ((N - 1 - i) // n)]
        if side[j] != side[r] or (course and _falling(xb, xa, j) != _falling(xb, xa, r)):
            d[i] = math.inf
        else:
            d[i] = state_distance(xb, j, r)
    return d


@njit(cache=True)
def _window_stats(kind, xb, ed, i0, i1, k_imp, k_stick):
    """Bell and clapper amplitudes, largest energy lost, impact and stick counts."""
    amp1 = amp2 = e_max = 0.0
    n_imp = n_stick = 0
    first = True
    for i in range(i0, i1):
        k = kind[i]
        if k < 0:
            continue
        a1, a2 = abs(xb[i, 0]), abs(xb[i, 1])
        if first or _gt(a1, amp1):
            amp1 = a1
        if first or _gt(a2, amp2):
            amp2 = a2
        if first or _gt(ed[i], e_max):
            e_max = ed[i]
        first = False
        if k == k_stick:
            n_stick += 1
            n_imp += 1
        elif k == k_imp:
            n_imp += 1
    return amp1, amp2, e_max, n_imp, n_stick


@njit(cache=True)
def amplitude_scale(xb, s, bell_amp):
    """Scale of the relative state tolerances: the largest of ``bell_amp`` and
    ``|w1|``, ``|w2|`` before the events ``s`` (at least 1e-12), rad or rad/s."""
    w = 0.0
    for q in range(s.shape[0]):
        for c in (2, 3):
            v = abs(xb[s[q], c])
            if (q == 0 and c == 2) or _gt(v, w):
                w = v
    scale = bell_amp
    if w > scale:
        scale = w
    if 1e-12 > scale:
        scale = 1e-12
    return scale


@njit(cache=True)
def analyse(t, kind, side, xb, xa, ed, t0, t1, settled, tol, max_n, transient_tol,
            k_imp, k_stick, k_turn, k_reverse):
    """Everything :func:`bellopt.classify.classify` computes from a log, in one pass.

    Returns ``(bell_amplitude, clapper_amplitude, max_energy_dissipated, n_impacts,
    n_sticks, n_reference, n, error, n_tested, period, transient_time, last)``: the
    counts of impacts (sticks included), sticks and reference events in the window
    ``t0 <= t <= t1`` (``n_reference = -1``: the log is not in time order, nothing
    else computed); the period search's ``n`` (0: none), error and the largest ``n``
    tested; and the indices of the impacts of the last period.
    """
    none = np.empty(0, np.int64)
    for i in range(1, t.shape[0]):
        if t[i] < t[i - 1]:  # not in time order: the bisections below would be wrong
            return 0.0, 0.0, 0.0, 0, 0, -1, 0, math.nan, 0, math.nan, math.nan, none
    i0 = np.searchsorted(t, t0, side="left")
    i1 = np.searchsorted(t, t1, side="right")
    amp1, amp2, e_max, n_imp, n_stick = _window_stats(kind, xb, ed, i0, i1, k_imp, k_stick)
    course = n_imp > 0
    if n_stick:
        a, b = k_stick, k_stick
    elif n_imp:
        a, b = k_imp, k_stick
    else:
        a, b = k_turn, k_reverse
    s = _pick(kind, i0, i1, a, b)
    if s.shape[0] == 0:
        return amp1, amp2, e_max, n_imp, n_stick, 0, 0, math.nan, 0, math.nan, math.nan, none
    scale = amplitude_scale(xb, s, amp1)
    n, err, tested = _find_period(t, side, xb, xa, s, course, settled, scale, t0, t1, tol,
                                  max_n)
    N = s.shape[0]
    if n == 0:
        return amp1, amp2, e_max, n_imp, n_stick, N, 0, err, tested, math.nan, math.nan, none
    j0, j1 = 0, t.shape[0]
    if not course:  # no impacts on the attractor: the transient lasts at least to the last one
        t_imp = 0.0
        for i in range(t.shape[0] - 1, -1, -1):
            if kind[i] == k_imp or kind[i] == k_stick:
                t_imp = max(t[i], 0.0)
                break
        j0, j1 = np.searchsorted(t, t_imp, side="left"), i1
    t_tr = transient(t, kind, side, xb, xa, j0, j1, a, b, course, n, transient_tol * scale)
    period = t[s[N - 1]] - t[s[N - 1 - n]]
    if not course:
        return amp1, amp2, e_max, n_imp, n_stick, N, n, err, tested, period, t_tr, none
    # The impacts of the last period (for sticking: those after the stick one period back).
    lo = t[s[N - 1 - n]] + 1e-12 if n_stick else t[s[N - n]]
    hi = t[s[N - 1]]
    last = _pick(kind, np.searchsorted(t, lo, side="left"), np.searchsorted(t, hi, side="right"),
                 k_imp, k_stick)
    return amp1, amp2, e_max, n_imp, n_stick, N, n, err, tested, period, t_tr, last
