"""The yoke-bell-clapper model in CasADi: the single source of the equations.

Everything that evaluates the physics (the compiled simulator kernel, the
classifier's checks, the optimiser) calls or is generated from the functions
built here. All parameters, the yoke offset ``l_r`` included, are symbolic
inputs, so derivatives with respect to them are available.

Conventions
-----------
- state ``x = (phi1, phi2, w1, w2)``: bell and clapper angles from the
  downward vertical (rad) and their rates (rad/s);
- parameter vector ``p`` in the order :data:`bellopt.params.PARAM_ORDER`
  (15 entries: the bell's, the motor zone's half-width and profile wavenumber, and
  last ``l_r`` in m);
- ``u`` is the *signed, gated* motor amplitude (N m): ``A * s`` inside the
  motor zone (``s`` = the bell's direction of motion, +1 or -1) and 0
  outside it. The motor torque is ``u cos(motor_wavenumber phi1)`` (``cos(7.5 phi1)``
  for the reference drive). Keeping ``s`` and the
  zone as discrete states of the hybrid system, not as ``sgn``/``if`` in the
  equations, leaves every phase smooth;
- relative angle ``r = phi2 - phi1``; contact on side ``sigma = +1`` at
  ``r = +alpha`` and on side ``sigma = -1`` at ``r = -alpha``.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import casadi as ca

from ..params import MOTOR_WAVENUMBER, MOTOR_ZONE, PARAM_ORDER

__all__ = ["Model", "build_model", "MOTOR_ZONE", "MOTOR_WAVENUMBER"]


@dataclass(frozen=True)
class Model:
    """CasADi functions of the hybrid model (all SX, all inputs symbolic).

    Attributes
    ----------
    free_rhs : casadi.Function
        ``(x[4], p[15], u) -> xdot[4]``: free flight.
    stuck_rhs : casadi.Function
        ``(x[4], p[15], u, sigma) -> (xdot[4], lam)``: clapper resting on the
        bell on side ``sigma``; ``lam`` (N m) is the contact torque, positive
        while the clapper presses on the bell (release when it turns negative).
    impact : casadi.Function
        ``(x[4], p[15]) -> (x_plus[4], E_d)``: restitution of the relative
        velocity by ``-sqrt(k)`` with angular momentum about o1 kept;
        ``E_d`` (J) is the kinetic energy lost.
    plastic : casadi.Function
        ``(x[4], p[15]) -> (x_plus[4], E_d)``: the perfectly plastic impact
        (relative velocity to zero, momentum kept), used when the clapper sticks.
    guards : casadi.Function
        ``(x[4], p[15]) -> g[2]``: ``(alpha - r, alpha + r)``, positive in free flight.
    energy : casadi.Function
        ``(x[4], p[15]) -> (T, V)``: kinetic and potential energy, J.
    momentum : casadi.Function
        ``(x[4], p[15]) -> H``: angular momentum about o1, kg m^2/s.
    mass_matrix : casadi.Function
        ``(x[4], p[15]) -> Mq[2x2]``.
    motor_torque : casadi.Function
        ``(x[4], p[15], u) -> M_t``: ``u cos(motor_wavenumber phi1)``, N m.
    loads_free : casadi.Function
        ``(x[4], p[15], u) -> (H, V)``: force of the bearings on the tower in
        free flight, N (docs/model.rst, 'Loads on the bearings'): ``H``
        horizontal, positive towards ``+phi1``; ``V`` vertical, positive downwards.
    loads_stuck : casadi.Function
        ``(x[4], p[15], u, sigma) -> (H, V)``: the same while the clapper is stuck on side ``sigma``.
    linear_momentum : casadi.Function
        ``(x[4], p[15]) -> (p_x, p_y)``: total linear momentum of bell and clapper, kg m/s
        (``x`` horizontal towards ``+phi1``, ``y`` upwards).
    bearing_impulse : casadi.Function
        ``(x_minus[4], x_plus[4], p[15]) -> (J_H, J_V)``: impulse of the bearings on the
        tower across an impact, N s, in the sign convention of ``H`` and ``V``.
    motor_reaction : casadi.Function
        ``(x[4], p[15], u) -> R_t``: torque of the motor on the frame, N m (``-M_t``).
    """

    free_rhs: ca.Function
    stuck_rhs: ca.Function
    impact: ca.Function
    plastic: ca.Function
    guards: ca.Function
    energy: ca.Function
    momentum: ca.Function
    mass_matrix: ca.Function
    motor_torque: ca.Function
    loads_free: ca.Function
    loads_stuck: ca.Function
    linear_momentum: ca.Function
    bearing_impulse: ca.Function
    motor_reaction: ca.Function


def _unpack(p):
    """Named parameters with the yoke offset applied (the model reference, docs/model.rst, 'The model')."""
    P = {name: p[i] for i, name in enumerate(PARAM_ORDER)}
    lr = P["lr"]
    L_r = P["L"] - lr
    P["B_br"] = P["B_b"] - P["M"] * P["L"] ** 2 + P["M"] * L_r ** 2
    P["L_r"] = L_r
    P["l_cr"] = P["l_c"] - lr
    return P


@functools.cache
def build_model() -> Model:
    """Build the CasADi functions of the model (cached: the model is immutable)."""
    x = ca.SX.sym("x", 4)
    p = ca.SX.sym("p", len(PARAM_ORDER))
    u = ca.SX.sym("u")
    sigma = ca.SX.sym("sigma")
    phi1, phi2, w1, w2 = x[0], x[1], x[2], x[3]
    P = _unpack(p)
    m, l, g, B_c = P["m"], P["l"], P["g"], P["B_c"]
    l_cr, B_br = P["l_cr"], P["B_br"]
    r = phi2 - phi1
    # phi2's sine and cosine from those of phi1 and r: |r| stays below pi/4, where a sine
    # needs no argument reduction, so the compiled kernel reduces one angle per evaluation.
    s1, c1, sr, cr = ca.sin(phi1), ca.cos(phi1), ca.sin(r), ca.cos(r)
    s2 = s1 * cr + c1 * sr
    c2 = c1 * cr - s1 * sr
    c = m * l_cr * l * cr
    s = m * l_cr * l * sr

    # Lagrangian pieces: T = 1/2 q'^T Mq q', V below; F = all non-inertial terms.
    M11 = B_br + m * l_cr ** 2
    M12 = c
    M22 = B_c
    Mq = ca.vertcat(ca.horzcat(M11, M12), ca.horzcat(M12, M22))
    motor = u * ca.cos(P["motor_wavenumber"] * phi1)
    F1 = (motor + s * w2 ** 2 - (P["M"] * P["L_r"] + m * l_cr) * g * s1
          - P["D_b"] * w1 + P["D_c"] * (w2 - w1))
    F2 = -s * w1 ** 2 - m * g * l * s2 - P["D_c"] * (w2 - w1)

    # Free flight: explicit 2x2 inverse keeps the generated code branch-free.
    det = M11 * M22 - M12 * M12
    a1 = (M22 * F1 - M12 * F2) / det
    a2 = (M11 * F2 - M12 * F1) / det
    free_rhs = ca.Function("free_rhs", [x, p, u], [ca.vertcat(w1, w2, a1, a2)],
                           ["x", "p", "u"], ["xdot"])

    # Stuck: r = sigma*alpha, phi1'' = phi2'' = a. With the unilateral constraint
    # c(q) = alpha - sigma r >= 0, grad c = sigma (1, -1), Mq q'' = F + lam grad c.
    a = (F1 + F2) / (M11 + 2 * M12 + M22)
    lam = sigma * ((M11 + M12) * a - F1)
    stuck_rhs = ca.Function("stuck_rhs", [x, p, u, sigma], [ca.vertcat(w1, w2, a, a), lam],
                            ["x", "p", "u", "sigma"], ["xdot", "lam"])

    # Impacts: momentum conjugate to a common rotation of both bodies is kept,
    # since the contact force is internal to it.
    h1 = M11 + M12
    h2 = M12 + M22
    H = h1 * w1 + h2 * w2
    T_kin = 0.5 * M11 * w1 ** 2 + 0.5 * M22 * w2 ** 2 + M12 * w1 * w2
    V = -(P["M"] * P["L_r"] + m * l_cr) * g * c1 - m * g * l * c2

    def _reset(rel_after):
        w1p = (H - h2 * rel_after) / (h1 + h2)
        w2p = w1p + rel_after
        xp = ca.vertcat(phi1, phi2, w1p, w2p)
        Tp = ca.substitute(T_kin, ca.vertcat(w1, w2), ca.vertcat(w1p, w2p))
        return xp, T_kin - Tp

    xp, Ed = _reset(-ca.sqrt(P["k"]) * (w2 - w1))
    impact = ca.Function("impact", [x, p], [xp, Ed], ["x", "p"], ["x_plus", "E_d"])
    xs, Eds = _reset(0 * w1)
    plastic = ca.Function("plastic", [x, p], [xs, Eds], ["x", "p"], ["x_plus", "E_d"])

    alpha = P["alpha"]
    guards = ca.Function("guards", [x, p], [ca.vertcat(alpha - r, alpha + r)], ["x", "p"], ["g"])
    energy = ca.Function("energy", [x, p], [T_kin, V], ["x", "p"], ["T", "V"])
    momentum = ca.Function("momentum", [x, p], [H], ["x", "p"], ["H"])
    mass_matrix = ca.Function("mass_matrix", [x, p], [Mq], ["x", "p"], ["Mq"])
    motor_torque = ca.Function("motor_torque", [x, p, u], [motor], ["x", "p", "u"], ["M_t"])

    # Loads (docs/model.rst, 'Loads on the bearings'). Bell centre of gravity at
    # L_r (sin phi1, -cos phi1), clapper axis at l_cr (sin phi1, -cos phi1), clapper
    # centre of gravity l further along (sin phi2, -cos phi2): the first moment of
    # mass along the bell's axis is the gravity torque's M L_r + m l_cr.
    # The motor and the bearing friction are couples, so only the bearing force
    # and gravity change the total linear momentum: F_bearing = dp/dt + (0, (M+m) g),
    # and the tower carries -F_bearing.
    S1 = P["M"] * P["L_r"] + m * l_cr
    weight = (P["M"] + m) * g

    def _bearing(acc1, acc2):
        dpx = S1 * (c1 * acc1 - s1 * w1 ** 2) + m * l * (c2 * acc2 - s2 * w2 ** 2)
        dpy = S1 * (s1 * acc1 + c1 * w1 ** 2) + m * l * (s2 * acc2 + c2 * w2 ** 2)
        return -dpx, weight + dpy

    loads_free = ca.Function("loads_free", [x, p, u], list(_bearing(a1, a2)),
                             ["x", "p", "u"], ["H", "V"])
    loads_stuck = ca.Function("loads_stuck", [x, p, u, sigma], list(_bearing(a, a)),
                              ["x", "p", "u", "sigma"], ["H", "V"])
    px = S1 * c1 * w1 + m * l * c2 * w2
    py = S1 * s1 * w1 + m * l * s2 * w2
    linear_momentum = ca.Function("linear_momentum", [x, p], [px, py], ["x", "p"],
                                  ["p_x", "p_y"])
    x_minus, x_plus = ca.SX.sym("x_minus", 4), ca.SX.sym("x_plus", 4)
    pm = linear_momentum(x_minus, p)
    pp = linear_momentum(x_plus, p)
    bearing_impulse = ca.Function("bearing_impulse", [x_minus, x_plus, p],
                                  [-(pp[0] - pm[0]), pp[1] - pm[1]],
                                  ["x_minus", "x_plus", "p"], ["J_H", "J_V"])
    motor_reaction = ca.Function("motor_reaction", [x, p, u], [-motor], ["x", "p", "u"],
                                 ["R_t"])
    return Model(free_rhs=free_rhs, stuck_rhs=stuck_rhs, impact=impact, plastic=plastic,
                 guards=guards, energy=energy, momentum=momentum, mass_matrix=mass_matrix,
                 motor_torque=motor_torque, loads_free=loads_free, loads_stuck=loads_stuck,
                 linear_momentum=linear_momentum, bearing_impulse=bearing_impulse,
                 motor_reaction=motor_reaction)
