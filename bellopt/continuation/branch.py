"""Pseudo-arclength (or natural-parameter) continuation of a periodic orbit.

The unknowns are ``y = (z, lam / h)``: the orbit's multiple-shooting vector
and the parameter scaled by the step ``h``; a step of arclength ``ds``
moves along the tangent of the branch (the null vector of the Jacobian
``[F_z, F_lam]``), then Newton's method corrects on the hyperplane
orthogonal to it. The ``z`` part of the inner product is weighted so that
the branch's first tangent has equal parts in ``z`` and ``lam``.

Between two accepted points the continuation watches test functions and
locates their zeros on the branch by the Illinois (false-position) method
along the same predictor-corrector line:

* stability: ``prod(mu - 1)`` (a multiplier through +1: a *fold* if the
  parameter turns back there, else a *branch point*), ``prod(mu + 1)``
  (*period doubling*), ``prod_{i<j}(mu_i mu_j - 1)`` (*torus*, when the
  zero is a complex pair on the unit circle);
* admissibility (:meth:`PhaseSystem.tests`): a phase of zero length, an
  impact approached at zero speed, an interior minimum of a guard at zero.
  At such a point the phase sequence is re-read from a short simulation
  started on the orbit just beyond it; if Newton's method finds an orbit
  with the new sequence close to the old one, the branch goes on with it
  (*sequence_change* or *grazing*, ``continued``), otherwise it stops.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..classify import classify
from ..orbit.periodic import OrbitNotFound
from ..orbit.phases import orbit_scheme
from ..sim.simulator import simulate
from .orbits import (
    along,
    amplitudes,
    bell_and_design,
    newton,
    phases_by_simulation,
    start_state,
    system_from_phases,
    update_phases,
    with_parameter,
)
from .result import BranchPoint, ContinuationOptions, ContinuationResult, SpecialPoint
from .system import PARAM_INDEX, PhaseSystem

__all__ = ["run_branch"]

_GRAZING_TESTS = ("approach", "contact")


@dataclass
class _Pt:
    """An accepted point: solution, parameter, unit tangent, multipliers, tests."""

    seg: int
    z: np.ndarray
    lam: float
    t: np.ndarray
    mu: np.ndarray
    tests: dict
    err: float
    iters: int = 0
    J: np.ndarray | None = None


class _Branch:
    """One continuation run (state shared by the steps; not public)."""

    def __init__(self, bell, q0, param, target, opts: ContinuationOptions, h: float,
                 direction=None):
        self.bell, self.q0 = bell, np.asarray(q0, float)
        # a parameter of q, or the distance along a straight path q0 + lam * direction
        self.k = PARAM_INDEX[param] if direction is None else np.asarray(direction, float)
        self.param, self.target, self.opts, self.h = param, float(target), opts, h
        self.dir = 1.0 if target >= self.lam0 else -1.0
        self.systems: list[PhaseSystem] = []
        self.theta = 1.0
        self.ltol = opts.locate_tol if opts.locate_tol is not None else 1e-3 * h

    # -- parameters and equations ----------------------------------------
    @property
    def lam0(self) -> float:
        """The parameter's start value (0 on a straight path)."""
        return float(self.q0[self.k]) if isinstance(self.k, int) else 0.0

    def q(self, lam: float) -> np.ndarray:
        if not isinstance(self.k, int):
            return self.q0 + lam * self.k
        return with_parameter(self.bell, self.q0, self.param, lam)

    def _jac(self, seg, z, lam):
        k = self.k if not isinstance(self.k, int) else along(self.bell, self.q0, self.param, lam)
        r, Jz, Jk = self.systems[seg].jacobians(z, self.q(lam), k)
        return r, Jz, Jk * self.h

    def _norm(self, v) -> float:
        return float(math.sqrt(self.theta ** 2 * (v[:-1] @ v[:-1]) + v[-1] ** 2))

    def _dot(self, a, b) -> float:
        return float(self.theta ** 2 * (a[:-1] @ b[:-1]) + a[-1] * b[-1])

    def tangent(self, seg, z, lam, t_prev):
        """Unit tangent at a solution, oriented like ``t_prev``, and the Jacobian
        ``[F_z, F_lam]`` there."""
        _, Jz, Jl = self._jac(seg, z, lam)
        J = np.column_stack([Jz, Jl])
        w = np.append(self.theta ** 2 * t_prev[:-1], t_prev[-1])
        rhs = np.zeros(len(z) + 1)
        rhs[-1] = 1.0
        t = np.linalg.solve(np.vstack([J, w]), rhs)
        return t / self._norm(t), J

    def correct(self, seg, y_pred, t, lam_fixed=None, J0=None):
        """Newton on the orbit equations plus the arclength condition (or at fixed
        parameter): ``(z, lam, residual, iterations)`` or None.

        With ``J0`` (the Jacobian ``[F_z, F_lam]`` at a nearby point) a chord
        iteration runs first, one residual per step; it hands over to full Newton
        if it does not converge quickly."""
        y = y_pred.copy()
        if lam_fixed is not None:
            y[-1] = lam_fixed / self.h
        w = np.append(self.theta ** 2 * t[:-1], t[-1])
        if J0 is not None:
            got = self._chord(seg, y, y_pred, w, J0, lam_fixed is not None)
            if got is not None and got[0] == "done":
                return got[1]
            if got is not None:
                y = got[1]
        for it in range(1, self.opts.max_newton + 1):
            lam = y[-1] * self.h
            r, Jz, Jl = self._jac(seg, y[:-1], lam)
            err = float(np.max(np.abs(r)))
            if not np.isfinite(err) or err > 1e2:
                return None
            if lam_fixed is None:
                g = np.append(r, w @ (y - y_pred))
                if err < self.opts.tol and abs(g[-1]) < 1e-9:
                    return y[:-1], lam, err, it
                A = np.vstack([np.column_stack([Jz, Jl]), w])
                try:
                    dy = np.linalg.solve(A, g)
                except np.linalg.LinAlgError:
                    return None
            else:
                if err < self.opts.tol:
                    return y[:-1], lam, err, it
                try:
                    dy = np.append(np.linalg.solve(Jz, r), 0.0)
                except np.linalg.LinAlgError:
                    return None
            y = y - dy
            if self._norm(dy) > 10 * math.sqrt(2):  # ran off: a far branch or divergence
                return None
        return None

    def _chord(self, seg, y, y_pred, w, J0, fixed: bool, max_iter: int = 8):
        """Chord iterations with the fixed matrix ``J0``: ``("done", result)``, ``("go", y)``
        (hand the iterate to Newton) or None (hand the start to Newton)."""
        import scipy.linalg as sla

        A = J0[:, :-1] if fixed else np.vstack([J0, w])
        try:
            lu = sla.lu_factor(A)
        except (ValueError, np.linalg.LinAlgError):
            return None
        prev = math.inf
        for it in range(1, max_iter + 1):
            lam = y[-1] * self.h
            r = self.systems[seg].residual(y[:-1], self.q(lam))
            err = float(np.max(np.abs(r)))
            if not np.isfinite(err) or err > 1e2:
                return None
            g = r if fixed else np.append(r, w @ (y - y_pred))
            if err < self.opts.tol and (fixed or abs(g[-1]) < 1e-9):
                return "done", (y[:-1].copy(), lam, err, it)
            if err > 0.7 * prev:  # not contracting fast enough: Newton takes over
                return "go", y
            prev = err
            dy = sla.lu_solve(lu, g)
            y = y - (np.append(dy, 0.0) if fixed else dy)
        return "go", y

    def make_point(self, seg, z, lam, t_prev, err, iters=0) -> _Pt:
        """An accepted point with its tangent, multipliers and tests."""
        t, J = self.tangent(seg, z, lam, t_prev)
        sys = self.systems[seg]
        q = self.q(lam)
        return _Pt(seg, z, lam, t, sys.multipliers(z, q), sys.tests(z, q), err, iters, J)

    def point_at(self, a: _Pt, s: float):
        """The branch point at arclength ``s`` from ``a`` along ``a``'s tangent line."""
        y0 = np.append(a.z, a.lam / self.h)
        got = self.correct(a.seg, y0 + s * a.t, a.t, J0=a.J)
        if got is None:
            return None
        z, lam, err, it = got
        return self.make_point(a.seg, z, lam, a.t, err, it)

    # -- test functions ----------------------------------------------------
    @staticmethod
    def stability_tests(mu) -> dict:
        mu = np.asarray(mu)
        ns = 1.0 + 0j
        for i in range(len(mu)):
            for j in range(i + 1, len(mu)):
                ns *= mu[i] * mu[j] - 1
        return {"fold": float(np.prod(mu - 1).real), "period_doubling": float(np.prod(mu + 1).real),
                "torus": float(ns.real)}

    def test_value(self, p: _Pt, name: str) -> float:
        if name == "tangent":
            return float(p.t[-1])
        if name in ("fold", "period_doubling", "torus"):
            return self.stability_tests(p.mu)[name]
        return float(p.tests.get(name, math.inf))

    def locate(self, a: _Pt, b_s: float, b: _Pt, name: str):
        """Zero of test ``name`` between ``a`` (s = 0) and ``b`` (s = ``b_s``), to the parameter
        tolerance: ``(s, point)``, the bracket end on ``b``'s side."""
        def val(p):
            # a test that is not defined at a point (inf: its feature is absent) counts as
            # positive; a secant through it means nothing, so such a bracket is bisected
            f = self.test_value(p, name)
            return f if math.isfinite(f) else math.inf

        s0, f0, p0 = 0.0, val(a), a
        s1, f1, p1 = b_s, val(b), b
        last = 0
        for _ in range(40):
            if abs(p1.lam - p0.lam) < self.ltol or abs(s1 - s0) < 1e-9:
                break
            if math.isfinite(f0) and math.isfinite(f1) and f1 != f0:
                s = s1 - f1 * (s1 - s0) / (f1 - f0)
            else:
                s = 0.5 * (s0 + s1)
            if not (min(s0, s1) < s < max(s0, s1)):
                s = 0.5 * (s0 + s1)
            p = self.point_at(a, s)
            if p is None:
                s = 0.5 * (s0 + s1)
                p = self.point_at(a, s)
                if p is None:
                    break
            f = val(p)
            if (f > 0) == (f1 > 0):
                s1, f1, p1 = s, f, p
                if last == 1:
                    f0 *= 0.5
                last = 1
            else:
                s0, f0, p0 = s, f, p
                if last == -1:
                    f1 *= 0.5
                last = -1
        return s1, p1


def _symmetric(sys: PhaseSystem, z) -> bool:
    """The orbit is its own mirror image (its states at the two zone-exit edges are opposite):
    a multiplier through +1 without a fold is then a symmetry-breaking pitchfork."""
    Y, _ = sys.unpack(z)
    ex = {ph.end_side: Y[(i + 1) % sys.n] for i, ph in enumerate(sys.phases) if ph.end == "zone_exit"}
    return bool(1 in ex and -1 in ex and np.allclose(ex[1], -ex[-1], atol=1e-6))


def _admissible_crossings(a: _Pt, b: _Pt) -> list:
    return [k for k, v in b.tests.items()
            if k in a.tests and a.tests[k] > 0 and v <= 0]


#: The largest arclength step (in the scaled unknowns, where the first tangent is (1, 1) / sqrt 2).
_DS_MAX = math.sqrt(2.0)


@dataclass
class _Walk:
    """The walk along a branch that the steps of :func:`run_branch` share: the engine, the
    accepted point, the step length, and the branch and special points emitted so far."""

    br: _Branch
    cur: _Pt
    ds_min: float
    progress: object = None  # progress(BranchPoint) or None
    ds: float = _DS_MAX
    n_changes: int = 0
    status: str = "stopped"
    message: str = ""
    points: list = field(default_factory=list)
    special: list = field(default_factory=list)


@dataclass
class _Trial:
    """One predictor-corrector step from the current point: the point found (None if the
    corrector failed or turned too sharply), its arclength and whether it is the target."""

    new: _Pt | None
    step_s: float
    final: bool


@dataclass
class _Cut:
    """Where the step is cut: the first zero of an admissibility test on it (``name``), or
    the whole step (``name`` None, ``pt`` the new point)."""

    s: float
    pt: _Pt
    name: str | None = None


def run_branch(bell, q0, param: str, target: float, system: PhaseSystem, z0, *,
               scheme: str, start_info: str, options: ContinuationOptions | None = None,
               progress=None, direction=None) -> ContinuationResult:
    """Continue the orbit ``(system, z0)`` at parameters ``q0`` in ``param`` to ``target``.

    Parameters
    ----------
    bell : Bell
        The bell (``q0`` carries its fields, ``l_r`` and ``T``).
    q0 : ndarray, shape (16,)
    param : str
        ``torque``, ``lr`` or a bell field; with ``direction``, a label of the path.
    target : float
        End value of the parameter (with ``direction``: of ``lam``, from 0).
    system : PhaseSystem
    z0 : ndarray
        A converged orbit of ``system`` at ``q0``.
    scheme, start_info : str
        Reported in the result.
    options : ContinuationOptions, optional
    progress : callable, optional
        Called with each accepted :class:`BranchPoint`.
    direction : ndarray, shape (16,), optional
        Continue along the straight path ``q0 + lam * direction`` in all the parameters
        at once, ``lam`` from 0 to ``target``, instead of in ``param`` alone.

    Returns
    -------
    ContinuationResult
    """
    opts = ContinuationOptions() if options is None else options
    t_wall = time.perf_counter()
    walk = _start(bell, q0, param, target, system, z0, opts, progress, direction)
    while _step(walk):
        pass
    br = walk.br
    return ContinuationResult(
        status=walk.status, message=walk.message, param=param, start=br.lam0,
        target=float(target), scheme=walk.points[0].scheme, start_info=start_info,
        points=tuple(walk.points), special=tuple(walk.special), systems=tuple(br.systems),
        base={"bell": bell, "q0": br.q0.copy()}, wall_time=time.perf_counter() - t_wall)


def _start(bell, q0, param, target, system, z0, opts, progress, direction) -> _Walk:
    """The engine, scaled by the first tangent, and the walk at the start point (emitted)."""
    lam0 = 0.0 if direction is not None else float(q0[PARAM_INDEX[param]])
    h = opts.step if opts.step is not None else max(abs(target - lam0) / 50, 1e-9)
    br = _Branch(bell, q0, param, target, opts, h, direction)
    br.systems.append(system)
    # first tangent: along the parameter, in the direction of the target
    t0 = np.zeros(len(z0) + 1)
    t0[-1] = br.dir
    t, _ = br.tangent(0, z0, lam0, t0)
    dz = np.linalg.norm(t[:-1]) / max(abs(t[-1]), 1e-12)
    br.theta = 1.0 / max(dz, 1e-9)
    err0 = float(np.max(np.abs(system.residual(z0, br.q(lam0)))))
    cur = br.make_point(0, z0, lam0, t0, err0)
    if cur.t[-1] * br.dir < 0:
        cur.t = -cur.t
    walk = _Walk(br, cur, ds_min=_DS_MAX * opts.min_step_fraction, progress=progress)
    _emit(walk, cur)
    return walk


def _step(walk: _Walk) -> bool:
    """One step along the branch, with the special points on it; False when the walk ends."""
    if len(walk.points) >= walk.br.opts.max_points:
        return _stop(walk, f"reached the limit of {walk.br.opts.max_points} points")
    trial = _predict_correct(walk)
    if trial.new is None:
        return _shrink(walk, trial)
    cut = _first_cut(walk, trial)
    _stability_points(walk, trial, cut)
    if cut.name is None:
        return _accept(walk, trial)
    return _change_sequence(walk, trial, cut)


def _emit(walk: _Walk, p: _Pt) -> int:
    """Record ``p`` as a branch point (and report it): its index."""
    br = walk.br
    sys = br.systems[p.seg]
    q = br.q(p.lam)
    phases = update_phases(sys, p.z, q)
    a_b, a_c = amplitudes(sys.trajectory(p.z, q))
    bp = BranchPoint(value=float(p.lam), period=float(sys.unpack(p.z)[1].sum()),
                     bell_amplitude=a_b, clapper_amplitude=a_c,
                     multipliers=tuple(complex(m) for m in p.mu),
                     stable=bool(np.max(np.abs(p.mu)) < 1.0), signature=sys.signature,
                     scheme=orbit_scheme(phases, q[:-1]), residual=p.err, segment=p.seg,
                     z=p.z.copy())
    walk.points.append(bp)
    if walk.progress is not None:
        walk.progress(bp)
    return len(walk.points) - 1


def _stop(walk: _Walk, reason: str, **detail) -> bool:
    """End the walk at the current point for ``reason`` (a ``stop`` special point): False."""
    walk.special.append(SpecialPoint("stop", float(walk.cur.lam), len(walk.points) - 1,
                                     {"reason": reason, **detail}))
    walk.message = reason
    return False


def _predict_correct(walk: _Walk) -> _Trial:
    """Predict along the tangent by the step (or onto the target, if it is nearer) and correct."""
    br, cur, ds = walk.br, walk.cur, walk.ds
    y = np.append(cur.z, cur.lam / br.h)
    lam_rate = cur.t[-1] * br.h  # d lam / d s
    if lam_rate * br.dir > 0 and (br.target - cur.lam) / lam_rate <= ds:
        step_s, final = (br.target - cur.lam) / lam_rate, True
        got = br.correct(cur.seg, y + step_s * cur.t, cur.t, lam_fixed=br.target, J0=cur.J)
    else:
        step_s, final = ds, False
        lam_fixed = None if br.opts.pseudo_arclength else cur.lam + ds * lam_rate
        got = br.correct(cur.seg, y + ds * cur.t, cur.t, lam_fixed=lam_fixed, J0=cur.J)
    new = None
    if got is not None:
        z, lam, err, iters = got
        new = br.make_point(cur.seg, z, lam, cur.t, err, iters)
        if br._dot(new.t, cur.t) < 0.8 and ds > walk.ds_min:  # turned too sharply: smaller step
            new = None
    return _Trial(new, step_s, final)


def _shrink(walk: _Walk, trial: _Trial) -> bool:
    """After a failed step: halve the step, or stop when it is below the smallest."""
    if trial.final and trial.step_s < walk.ds_min:
        return _stop(walk, f"no convergence at the target value {walk.br.target:g}")
    walk.ds = min(walk.ds, trial.step_s) / 2
    if walk.ds < walk.ds_min:
        return _stop(walk, f"the corrector failed at steps down to "
                           f"{walk.ds * 2 * walk.br.h / _DS_MAX:.3g} (parameter units) beyond "
                           f"{walk.cur.lam:.6g}; no orbit found further along the branch",
                     last_residual=None)
    return True


def _first_cut(walk: _Walk, trial: _Trial) -> _Cut:
    """The first zero on the step of an admissibility test (the sequence ends there)."""
    cut = _Cut(trial.step_s, trial.new)
    for name in _admissible_crossings(walk.cur, trial.new):
        s_loc, p_loc = walk.br.locate(walk.cur, trial.step_s, trial.new, name)
        if s_loc <= cut.s:
            cut = _Cut(s_loc, p_loc, name)
    return cut


def _stability_points(walk: _Walk, trial: _Trial, cut: _Cut) -> None:
    """Locate and emit, in order along the step, the stability changes before the cut."""
    br, cur = walk.br, walk.cur
    sa, sb = br.stability_tests(cur.mu), br.stability_tests(cut.pt.mu)
    events = []
    for name in ("fold", "period_doubling", "torus"):
        if (sa[name] > 0) != (sb[name] > 0):
            s_loc, p_loc = br.locate(cur, cut.s, cut.pt, name)
            events.append((s_loc, name, p_loc))
    events.sort(key=lambda e: e[0])
    prev = cur
    for _s_loc, name, p_loc in events:
        if _stability_point(walk, name, p_loc, prev, trial.new, cut.pt):
            prev = p_loc


def _stability_point(walk: _Walk, name: str, p: _Pt, prev: _Pt, new: _Pt, after: _Pt) -> bool:
    """Emit the zero ``p`` of stability test ``name`` as a special point (``prev``: the point
    before it, ``after``: the end of the step), unless it is no bifurcation; whether emitted."""
    mu = p.mu
    j = int(np.argmin(np.abs(np.abs(mu) - 1)))
    kind = name
    if name == "fold":
        kind = "fold" if p.t[-1] * prev.t[-1] < 0 or walk.cur.t[-1] * new.t[-1] < 0 \
            else "branch_point"
    elif name == "torus" and (abs(mu[j].imag) < 1e-6 or abs(abs(mu[j]) - 1) > 1e-3):
        return False  # a real pair with product 1 (neutral saddle): not a bifurcation
    idx = _emit(walk, p)
    sys = walk.br.systems[p.seg]
    walk.special.append(SpecialPoint(kind, float(p.lam), idx, {
        "critical_multiplier": [float(mu[j].real), float(mu[j].imag)],
        "multipliers": [[float(m.real), float(m.imag)] for m in mu],
        "stable_before": bool(np.max(np.abs(prev.mu)) < 1),
        "stable_after": bool(np.max(np.abs(after.mu)) < 1),
        "signature": sys.signature,
        "symmetric_orbit": _symmetric(sys, p.z)}))
    return True


def _accept(walk: _Walk, trial: _Trial) -> bool:
    """Take the new point; end at the target, or after turning back past the start."""
    br = walk.br
    walk.cur = cur = trial.new
    _emit(walk, cur)
    if trial.final:
        walk.status, walk.message = "ok", f"reached {br.param} = {br.target:g}"
        walk.special.append(SpecialPoint("end", float(cur.lam), len(walk.points) - 1, {}))
        return False
    if cur.iters <= 5:
        walk.ds = min(walk.ds * 1.5, _DS_MAX)
    if (cur.lam - br.lam0) * br.dir < -abs(br.h):
        return _stop(walk, "the branch turned back past its start value (after a fold)")
    return True


def _change_sequence(walk: _Walk, trial: _Trial, cut: _Cut) -> bool:
    """The sequence stops describing the motion at the cut: go on with a new sequence found
    just beyond it, or stop there (with where a simulation from there goes)."""
    br, g = walk.br, cut.pt
    idx = _emit(walk, g)
    kind = "grazing" if cut.name.split(":")[0] in _GRAZING_TESTS else "sequence_change"
    detail = {"test": cut.name, "from": br.systems[g.seg].signature}
    walk.cur = g
    switched = None
    if walk.n_changes < br.opts.max_sequence_changes:
        switched = _switch(br, g)
    if switched is None:
        detail.update(continued=False)
        detail.update(_fate(br, g))
        walk.special.append(SpecialPoint(kind, float(g.lam), idx, detail))
        return _stop(walk, f"{kind} at {br.param} = {g.lam:.6g} ({cut.name}); no orbit with a "
                           f"new phase sequence continues it",
                     **{k: v for k, v in detail.items() if k == "goes_to"})
    walk.n_changes += 1
    walk.cur = switched
    detail.update(continued=True, to=br.systems[switched.seg].signature)
    walk.special.append(SpecialPoint(kind, float(g.lam), idx, detail))
    _emit(walk, switched)
    walk.ds = max(walk.ds / 2, walk.ds_min)
    return True


def _switch(br: _Branch, g: _Pt):
    """Orbit with a new phase sequence just beyond the point ``g`` (None if none is found)."""
    sys = br.systems[g.seg]
    s_b = min(max(0.05 * math.sqrt(2), 20 * br.ltol / max(abs(g.t[-1]) * br.h, 1e-12)), 0.5)
    beyond = br.point_at(g, s_b)
    lam_b = beyond.lam if beyond is not None else g.lam + br.dir * 0.02 * br.h
    q = br.q(lam_b)
    try:
        bell, lr, torque = bell_and_design(br.bell, q)
        _, D = sys.unpack(g.z)
        phases = phases_by_simulation(bell, lr, torque, start_state(sys, g.z, br.q(g.lam)),
                                      float(D.sum()), sys.phases[-1].end_side)
    except (OrbitNotFound, ValueError):
        return None
    if any(ph.mode == "stuck" or ph.end == "stick" for ph in phases):
        return None
    new_sys, z_guess = system_from_phases(phases)
    if new_sys.signature == sys.signature:
        return None
    z, err = newton(new_sys, z_guess, q, tol=br.opts.tol)
    if z is None:
        return None
    Y_new, D_new = new_sys.unpack(z)
    Y_old, D_old = sys.unpack(g.z)
    if np.max(np.abs(Y_new[0] - Y_old[0])) > 0.05 or abs(D_new.sum() - D_old.sum()) > 0.05 * D_old.sum():
        return None
    tests = new_sys.tests(z, q)
    if min(tests.values()) <= 0:
        return None
    br.systems.append(new_sys)
    seg = len(br.systems) - 1
    t0 = np.zeros(len(z) + 1)
    t0[-1] = br.dir if g.t[-1] * br.dir >= 0 else -br.dir
    p = br.make_point(seg, z, lam_b, t0, err)
    if p.t[-1] * t0[-1] < 0:
        p.t = -p.t
    return p


def _fate(br: _Branch, g: _Pt) -> dict:
    """Where a run started on the orbit just beyond ``g`` goes (600 s, settled judge)."""
    sys = br.systems[g.seg]
    lam_b = g.lam + br.dir * max(10 * br.ltol, 0.01 * br.h)
    try:
        bell, lr, torque = bell_and_design(br.bell, br.q(lam_b))
        run = simulate(bell, lr=lr, torque=torque, t_end=600.0,
                       x0=start_state(sys, g.z, br.q(g.lam)))
        return {"goes_to": classify(run).scheme, "checked_at": float(lam_b)}
    except ValueError:
        return {}
