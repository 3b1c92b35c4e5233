"""Compiled evaluation of the generated load functions over many states (numba).

Private: :func:`bellopt.loads.loads` is the public entry. The equations come from
:mod:`bellopt.sim._generated_loads`, generated from the CasADi model.
"""
import numpy as np
from numba import njit

from ..params import WAVENUMBER_INDEX
from ..sim import _generated_loads as G
from ..sim._generated import params_tuple
from ..sim.events import EVENT_CODE

__all__ = ["bearing_forces", "impulses", "momenta", "run_loads"]

# Event kinds the discrete state follows (numba reads module globals as constants).
_IMPACT, _STICK, _RELEASE = EVENT_CODE["impact"], EVENT_CODE["stick"], EVENT_CODE["release"]
_ZONE_ENTER, _ZONE_EXIT = EVENT_CODE["zone_enter"], EVENT_CODE["zone_exit"]
_REVERSE = EVENT_CODE["motor_reverse"]


@njit(cache=True, inline='always')
def _amp(t, breaks, coefs, k):
    """Amplitude at ``t`` (N m) and the schedule interval, searched on from ``k`` (t ascending)."""
    n = breaks.shape[0]
    while k + 1 < n and t >= breaks[k + 1]:
        k += 1
    return coefs[k, 0] + t * (coefs[k, 1] + t * coefs[k, 2]), k


@njit(cache=True)
def _hv(x, p, u, mode, sigma):
    """``(H, V)`` in the phase ``mode``; not inlined, so its two bodies compile once."""
    if mode == 0:
        return G.loads_free(x, p, u)
    return G.loads_stuck(x, p, u, sigma)


@njit(cache=True)
def run_loads(st, sx, et, ek, es, exb, exa, p, breaks, coefs, zone0, s0, out_s, out_e,
              t_events):
    """Loads of a run in one pass over its samples and events (both in time order).

    The discrete state (phase, contact side, motor zone) is the simulator's: that after
    the last event before a sample. ``out_s`` (n, 3): ``H, V, M_t`` at the samples;
    ``out_e`` (e, 4): ``H, V`` before and after each event at or after ``t_events`` (NaN
    before it: those events only carry the discrete state forward).
    """
    mode, sigma, zone = 0, 1.0, zone0
    # the parameters and states as tuples: kept in registers, no array view per sample
    p = params_tuple(p)
    ks, ke = 0, 0
    n, ne = st.shape[0], et.shape[0]
    i = 0
    for j in range(ne + 1):
        t_next = et[j] if j < ne else np.inf
        # Samples up to event j (a sample at its time is the state before it): the
        # discrete state after event j - 1.
        while i < n and st[i] <= t_next:
            x = (sx[i, 0], sx[i, 1], sx[i, 2], sx[i, 3])
            a, ks = _amp(st[i], breaks, coefs, ks)
            s = 1.0 if x[2] >= 0.0 else -1.0
            if x[2] == 0.0 and j == 0:
                s = s0
            mt = a * zone * s * np.cos(p[WAVENUMBER_INDEX] * x[0])
            r = _hv(x, p, a * zone * s, mode, sigma)
            out_s[i, 0] = r[0]
            out_s[i, 1] = r[1]
            out_s[i, 2] = mt
            i += 1
        if j == ne:
            break
        kind = ek[j]
        a, ke = _amp(et[j], breaks, coefs, ke)
        xb = (exb[j, 0], exb[j, 1], exb[j, 2], exb[j, 3])
        xa = (exa[j, 0], exa[j, 1], exa[j, 2], exa[j, 3])
        sb = 1.0 if xb[2] >= 0.0 else -1.0
        if kind == _REVERSE:
            sb = -float(es[j])
        wanted = et[j] >= t_events
        if wanted:
            rb = _hv(xb, p, a * zone * sb, mode, sigma)
        if kind == _STICK:
            mode, sigma = 1, float(es[j])
        elif kind == _RELEASE:
            mode = 0
        elif kind == _ZONE_ENTER:
            zone = 1
        elif kind == _ZONE_EXIT:
            zone = 0
        sa = 1.0 if xa[2] >= 0.0 else -1.0
        if kind == _REVERSE:
            sa = float(es[j])
        if not wanted:
            for q in range(4):
                out_e[j, q] = np.nan
            continue
        # A turning point or a passage jumps neither the state nor the discrete state (about
        # half of a full recording's events): the loads after it are those before it.
        same = (kind != _STICK and kind != _RELEASE and kind != _ZONE_ENTER
                and kind != _ZONE_EXIT and kind != _REVERSE and sa == sb and xa[0] == xb[0]
                and xa[1] == xb[1] and xa[2] == xb[2] and xa[3] == xb[3])
        ra = rb if same else _hv(xa, p, a * zone * sa, mode, sigma)
        out_e[j, 0] = rb[0]
        out_e[j, 1] = rb[1]
        out_e[j, 2] = ra[0]
        out_e[j, 3] = ra[1]


@njit(cache=True)
def _forces(x, p, u, mode, sigma, out):
    for i in range(x.shape[0]):
        if mode[i] == 0:
            r = G.loads_free(x[i], p, u[i])
        else:
            r = G.loads_stuck(x[i], p, u[i], sigma[i])
        out[i, 0] = r[0]
        out[i, 1] = r[1]


@njit(cache=True)
def _impulses(xb, xa, p, out):
    for i in range(xb.shape[0]):
        r = G.bearing_impulse(xb[i], xa[i], p)
        out[i, 0] = r[0]
        out[i, 1] = r[1]


@njit(cache=True)
def _momenta(x, p, out):
    for i in range(x.shape[0]):
        r = G.linear_momentum(x[i], p)
        out[i, 0] = r[0]
        out[i, 1] = r[1]


def bearing_forces(x, p, u, mode, sigma):
    """``(H, V)`` at states ``x`` (n, 4) with motor input ``u`` (n,), phase ``mode`` (n,)
    (0 free flight, 1 stuck) and contact side ``sigma`` (n,); N, shape (n, 2)."""
    x = np.ascontiguousarray(x, dtype=float).reshape(-1, 4)
    out = np.empty((x.shape[0], 2))
    _forces(x, np.ascontiguousarray(p, dtype=float), np.ascontiguousarray(u, dtype=float),
            np.ascontiguousarray(mode, dtype=np.int64), np.ascontiguousarray(sigma, dtype=float),
            out)
    return out


def impulses(xb, xa, p):
    """Bearing impulses ``(J_H, J_V)`` across jumps ``xb -> xa`` (n, 4); N s, shape (n, 2)."""
    xb = np.ascontiguousarray(xb, dtype=float).reshape(-1, 4)
    xa = np.ascontiguousarray(xa, dtype=float).reshape(-1, 4)
    out = np.empty((xb.shape[0], 2))
    _impulses(xb, xa, np.ascontiguousarray(p, dtype=float), out)
    return out


def momenta(x, p):
    """Total linear momentum ``(p_x, p_y)`` at states ``x`` (n, 4); kg m/s, shape (n, 2)."""
    x = np.ascontiguousarray(x, dtype=float).reshape(-1, 4)
    out = np.empty((x.shape[0], 2))
    _momenta(x, np.ascontiguousarray(p, dtype=float), out)
    return out
