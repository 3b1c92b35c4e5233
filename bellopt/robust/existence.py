"""Does the target's stable orbit exist on a plant? Continuation from the nominal orbit.

A launch can only reach a scheme whose periodic orbit exists and is stable on
the plant. :func:`target_orbit_on_plant` continues the nominal plant's orbit of
the target (:func:`bellopt.continuation.start_orbit`) to the plant's
parameters with pseudo-arclength continuation that follows phase-sequence
changes: along the straight line from the nominal parameters to the plant's,
every parameter that differs at once (or, ``route="axes"``, one parameter at a
time: the bell fields, then ``l_r``, then the delivered torque ``gain * T``, and
in the reverse order if a branch ends); it then checks by simulation: the plant
started on the continued orbit's state must stay on the target. Verdicts:

``"stable"``
    The continued orbit at the plant's parameters is of the target scheme, all
    Floquet multipliers inside the unit circle, and the simulation check stays on it.
``"unstable"``
    It exists at the plant's parameters but is not stable (a multiplier of
    modulus >= 1) or the simulation leaves it.
``"lost"``
    The branch ends before the plant's parameters (a fold, a grazing or
    sequence change without continuation), or it reaches them as another scheme.

"unstable" and "lost" mean: no stable orbit of the target *connected to the
nominal one along this path*; the run from the nominal orbit's state on the
plant (``from_nominal_state``) is reported beside it as a second, independent check.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..classify import classify
from ..continuation.branch import run_branch
from ..continuation.orbits import start_state
from ..continuation.result import ContinuationOptions
from ..continuation.system import PARAM_INDEX
from ..sim.simulator import simulate

__all__ = ["OrbitExistence", "target_orbit_on_plant"]


@dataclass(frozen=True)
class OrbitExistence:
    """What :func:`target_orbit_on_plant` returns.

    Attributes
    ----------
    status : str
        ``"stable"``, ``"unstable"`` or ``"lost"`` (see the module docstring).
    message : str
        One sentence: where the branch ended or the largest multiplier.
    plant : str
        The plant's label.
    max_modulus : float
        Largest Floquet multiplier modulus at the plant's parameters (NaN when lost).
    path : tuple of dict
        One per continued branch (one for the straight route, one per parameter for the
        axes): ``param, start, target, status, message, scheme, stable, max_modulus`` at
        the branch's last point.
    on_orbit_run : str or None
        Scheme settled from the continued orbit's state on the plant (None when lost).
    from_nominal_state : str
        Scheme settled on the plant from the nominal orbit's state.
    wall_time : float
        s.
    """

    status: str
    message: str
    plant: str
    max_modulus: float
    path: tuple
    on_orbit_run: str | None
    from_nominal_state: str
    wall_time: float

    @property
    def exists(self) -> bool:
        """True when the verdict is ``"stable"``."""
        return self.status == "stable"

    def to_dict(self) -> dict:
        """Plain-type fields.

        Returns
        -------
        dict
        """
        return {**self.__dict__, "path": [dict(p) for p in self.path]}


def _settle_from(plant, torque, x0, t_end=600.0):
    run = simulate(plant.bell, lr=plant.lr, torque=torque, t_end=t_end, x0=np.asarray(x0, float))
    return classify(run).scheme if run.status == "ok" else f"({run.status})"


def _path(plant, nominal_bell, torque):
    """``[(param, value)]`` from the nominal plant to ``plant``."""
    steps = [(k, float(getattr(plant.bell, k))) for k in plant.bell.__dataclass_fields__
             if k != "name" and getattr(plant.bell, k) != getattr(nominal_bell, k)]
    return steps + [("lr", float(plant.lr)), ("torque", plant.torque_gain * float(torque))]


def _straight(steps, start, bell, step_fraction):
    """Continue ``start`` along the straight path from its parameters to the plant's, all
    parameters at once; (system, z, q, path, reason lost or None)."""
    q0 = np.array(start.q, float)
    q1 = q0.copy()
    for param, value in steps:
        q1[PARAM_INDEX[param]] = value
    if np.array_equal(q1, q0):
        return start.system, start.z, q0, [], None
    opts = ContinuationOptions(step=step_fraction, max_points=400)
    res = run_branch(bell, q0, "path", 1.0, start.system, start.z, scheme=start.scheme,
                     start_info="", options=opts, direction=q1 - q0)
    last = res.points[-1]
    changed = ", ".join(p for p, _ in steps)
    path = [{"param": f"straight path ({changed})", "start": 0.0, "target": 1.0,
             "status": res.status, "message": res.message, "scheme": last.scheme,
             "stable": bool(last.stable), "max_modulus": last.max_modulus}]
    if res.status != "ok":
        return start.system, start.z, q0, path, (
            f"the branch ends at {last.value:.3g} of the straight path from the nominal "
            f"plant's parameters to this plant's: {res.message}")
    return res.systems[last.segment], last.z, q1, path, None


def _follow(steps, start, bell, step_fraction):
    """Continue ``start`` along ``steps``; (system, z, q, path, reason lost or None)."""
    system, z, q = start.system, start.z, np.array(start.q, float)
    path = []
    for param, value in steps:
        k = PARAM_INDEX[param]
        if value == q[k]:
            continue
        opts = ContinuationOptions(step=abs(value - q[k]) * step_fraction, max_points=400)
        res = run_branch(bell, q, param, value, system, z, scheme=start.scheme, start_info="",
                         options=opts)
        last = res.points[-1]
        path.append({"param": param, "start": float(q[k]), "target": value,
                     "status": res.status, "message": res.message, "scheme": last.scheme,
                     "stable": bool(last.stable), "max_modulus": last.max_modulus})
        if res.status != "ok":
            return system, z, q, path, (f"the branch ends while continuing {param} to "
                                        f"{value:.6g}: {res.message}")
        system, z = res.systems[last.segment], last.z
        q = q.copy()
        q[k] = value
    return system, z, q, path, None


def target_orbit_on_plant(plant, *, start, bell, lr: float, torque: float,
                          step_fraction: float = 0.05, route: str = "straight") -> OrbitExistence:
    """Continue the nominal orbit of the target to ``plant`` and judge its stability there.

    Parameters
    ----------
    plant : Plant
        The plant (its bell, ``l_r``, torque gain).
    start : StartOrbit
        The target's orbit on the nominal plant (:func:`bellopt.continuation.start_orbit`).
    bell : Bell
        The nominal bell.
    lr : float
        The nominal yoke offset, m.
    torque : float
        The nominal torque ``T``, N m (the plant receives ``gain * T``).
    step_fraction : float
        Largest continuation step as a fraction of each parameter's change.
    route : str
        ``"straight"``: one branch along the straight line from the nominal parameters to
        the plant's, all of them at once; ``"axes"``: one parameter at a time (the bell
        fields, ``l_r``, the torque), and in the reverse order if that order ends.

    Returns
    -------
    OrbitExistence
    """

    t0 = time.perf_counter()
    T = plant.torque_gain * float(torque)
    from_nom = _settle_from(plant, T, start_state(start.system, start.z, start.q))
    steps = _path(plant, bell, torque)
    if route not in ("straight", "axes"):
        raise ValueError(f"route must be 'straight' or 'axes', got {route!r}")
    if route == "straight":
        system, z, q, path, lost = _straight(steps, start, bell, step_fraction)
    else:
        reasons = []  # a branch can end on one path and not on another: both orders
        for order in (steps, steps[::-1]) if len(steps) > 1 else (steps,):
            system, z, q, path, lost = _follow(order, start, bell, step_fraction)
            if lost is None:
                break
            reasons.append(lost)
        if lost is not None:
            lost = "; in the reverse order, ".join(reasons)
    wall = time.perf_counter() - t0
    common = dict(plant=plant.label, path=tuple(path), from_nominal_state=from_nom)
    if lost is not None:
        return OrbitExistence("lost", lost, max_modulus=math.nan, on_orbit_run=None,
                              wall_time=wall, **common)
    last = path[-1] if path else {"scheme": start.scheme, "stable": True,
                                  "max_modulus": math.nan}
    on_orbit = _settle_from(plant, T, start_state(system, z, q))
    wall = time.perf_counter() - t0
    target = start.scheme
    if last["scheme"] != target:
        return OrbitExistence("lost", f"the continued orbit is {last['scheme']} at the plant's "
                              f"parameters", max_modulus=last["max_modulus"],
                              on_orbit_run=on_orbit, wall_time=wall, **common)
    if not last["stable"] or on_orbit != target:
        return OrbitExistence("unstable", f"the {target} orbit exists at the plant's parameters "
                              f"but is unstable (largest multiplier modulus "
                              f"{last['max_modulus']:.4g}; from its state the plant settles in "
                              f"{on_orbit})", max_modulus=last["max_modulus"],
                              on_orbit_run=on_orbit, wall_time=wall, **common)
    return OrbitExistence("stable", f"stable {target} orbit at the plant's parameters (largest "
                          f"multiplier modulus {last['max_modulus']:.4g})",
                          max_modulus=last["max_modulus"], on_orbit_run=on_orbit, wall_time=wall,
                          **common)
