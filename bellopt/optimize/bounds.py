"""The physical lower bound on the launch time.

The motor's work on the bell over one pass through its zone is at most
``A_max * integral of cos(7.5 phi1) over |phi1| <= pi/15 = A_max * 2/7.5`` J
(half of that for the first push, which starts at rest at ``phi1 = 0``), and
damping and impacts only take energy away. Reaching the target orbit's
energy ``E*`` at its zone exit from rest (energy ``E0``) therefore takes at
least

    n = ceil((E* - E0 - A_max/7.5) / (A_max * 2/7.5))

further passes, and successive passes are at least a half-period of the
bell apart. The half-period used is the smaller of the linearised bell
mode's (the bell's swing period grows with amplitude) and half the target
orbit's period:

    t_lb = n * tau_min.
"""
from __future__ import annotations

import math

import numpy as np

from ..params import WAVENUMBER_INDEX, ZONE_INDEX
from ..sim.model import build_model
from .results import LaunchBound

__all__ = ["launch_time_bound", "linear_half_period"]


def linear_half_period(p) -> float:
    """Half-period of the bell-dominated mode of the linearised model at rest, s.

    Parameters
    ----------
    p : array_like, shape (15,)
        Model parameters.
    """
    m = build_model()
    import casadi as ca

    x = ca.SX.sym("x", 4)
    f = m.free_rhs(x, p, 0.0)
    A = np.asarray(ca.Function("A", [x], [ca.jacobian(f, x)])(np.zeros(4)))
    vals, vecs = np.linalg.eig(A)
    best, tau = -1.0, math.inf
    for j in range(4):
        w = abs(vals[j].imag)
        if w <= 0:
            continue
        share = abs(vecs[0, j]) / (abs(vecs[0, j]) + abs(vecs[1, j]))
        if share > best:
            best, tau = share, math.pi / w
    return tau


def launch_time_bound(orbit, amax: float, p) -> LaunchBound:
    """Lower bound on the time from rest to the target orbit.

    Parameters
    ----------
    orbit : PeriodicOrbit
    amax : float
        Largest motor amplitude, N m.
    p : array_like, shape (15,)

    Returns
    -------
    LaunchBound
    """
    m = build_model()
    E0 = float(sum(m.energy(np.zeros(4), p)))
    E_star = min(float(sum(m.energy(x, p))) for x in orbit.zone_exits.values())
    # a pass gives amax times the profile's integral over the zone, 2 sin(k zone) / k (2 zone
    # if flat); written so that the reference's cos profile (sin(k zone) = 1) gives the same
    # floating-point figures as 2 amax / k
    zone, k = float(p[ZONE_INDEX]), float(p[WAVENUMBER_INDEX])
    if k == 0.0:
        per_pass, first = amax * 2.0 * zone, amax * zone
    else:
        s = math.sin(k * zone)
        per_pass, first = amax * 2.0 * s / k, amax * s / k
    need = E_star - E0
    n = max(0, math.ceil((need - first) / per_pass))
    tau = min(linear_half_period(p), orbit.period / 2)
    return LaunchBound(time=n * tau, passes=n, half_period=tau, energy_needed=need,
                       energy_per_pass=per_pass)
