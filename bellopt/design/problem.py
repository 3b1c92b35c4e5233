"""Design problems as TOML files: :func:`load_problem` -> :class:`Problem`.

The format (every field, its unit and its default) is documented in the
user guide, docs/guide/problems.rst. Loading validates everything before any
work starts; a :class:`ProblemError` names the file, the key and what is
allowed.
"""
from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field, fields
from pathlib import Path

from ..classify import DEFAULT_AT, SCHEMES
from ..loads.belfry import belfry_from_table
from ..params import (
    MOTOR_KEYS,
    PROVENANCE_FIELDS,
    Bell,
    BellFile,
    ParameterError,
    alpha_in_radians,
    bell_from_table,
    heart_of_lodz,
    motor_fields,
    read_bell,
)
from ..robust.uncertainty import MAX_PLANTS, UncertaintySet
from ..sim.schedules import QuadraticLaunch
from .recommend import CRITERIA, LIMIT_KEYS, SENSORS

__all__ = ["Problem", "Range", "MotorLimits", "load_problem", "ProblemError", "OBJECTIVES"]

#: What a problem can optimise, and the design-table column it sorts by.
OBJECTIVES = {
    "shortest_launch": "transient_best",
    "smallest_motor": "torque",
    "largest_robustness": "robustness_score",
    "smallest_impact_energy": "max_energy_dissipated",
    "smallest_horizontal_load": "peak_horizontal_kN",
}


class ProblemError(ParameterError):
    """A problem file that cannot be used as it is (a user error)."""


@dataclass(frozen=True)
class Range:
    """A design variable: a single value (``lo == hi``) or a grid ``lo, lo+step, ..., hi``.

    Attributes
    ----------
    lo, hi : float
        Bounds, in the variable's unit (m for ``lr``, N m for ``torque``).
    step : float
        Grid step, same unit; ignored for a single value.
    """

    lo: float
    hi: float
    step: float

    @property
    def fixed(self) -> bool:
        return self.lo == self.hi

    def values(self):
        import numpy as np

        if self.fixed:
            return np.array([self.lo])
        n = int(math.floor((self.hi - self.lo) / self.step + 1e-9)) + 1
        return np.round(self.lo + self.step * np.arange(n), 10)


@dataclass(frozen=True)
class MotorLimits:
    """Motor amplitude limits for launches, N m.

    ``amax = None`` means the default ``max(2 T, peak of the quadratic launch)``.
    ``sensor`` is what the drive senses (one of :data:`bellopt.design.recommend.SENSORS`):
    it decides which launch kinds it can run. ``switch_noise`` (s; None: the zone-switch
    launch's default) and ``hold_settled`` describe the zone switch of a drive that has
    one (see :func:`bellopt.control.zone_switch.noisy_switch`).
    """

    amax: float | None = None
    amin: float = 0.0
    braking: bool = False
    sensor: str = "none"
    # out of the repr, which the launch cache keys hash: the keys of files without them
    # stay as they were (the solver adds them to the key when they are set)
    switch_noise: float | None = field(default=None, repr=False)
    hold_settled: bool = field(default=False, repr=False)


@dataclass(frozen=True)
class Problem:
    """A design problem (file format: docs/guide/problems.rst).

    Attributes
    ----------
    name : str
    description : str
    bell : Bell
    lr : Range
        Yoke offset, m.
    torque : Range
        Nominal motor torque ``T``, N m.
    motor : MotorLimits
    schemes : tuple of str
        The wanted ringing scheme(s); with two or more, one yoke must give each
        of them at some torque (switching by torque).
    objective : str
        One of :data:`OBJECTIVES`.
    candidates : int
        How many of the best designs get the launch comparison and optimisation.
    optimise_launch : bool
    settled_at, perceived_at : float
        s; the diagram's judging times (38 min + 2 min recorded; 2 min).
    figures : bool
    source : str
        The file's text (for provenance).
    path : Path or None
    uncertainty : UncertaintySet
        The ``[uncertainty]`` table (default: the default set of :mod:`bellopt.robust`).
    plants, seed : int
        Plants sampled from it for the robustness figures, and their seed.
    belfry : Belfry or None
        The ``[belfry]`` table (load limits, tower modes; :mod:`bellopt.loads.belfry`).
    bell_note : str
        Which bell fields were taken from the reference bell ("" if none).
    bell_sources : dict
        Where each of the bell's parameters came from (:attr:`~bellopt.params.BellFile.sources`).
    quadratic : QuadraticLaunch
        The quadratic launch: ``[motor]`` ``quadratic_D1``, ``quadratic_D2``, else
        derived for the bell (:meth:`~bellopt.sim.QuadraticLaunch.for_bell`).
    weights : dict
        Design criterion -> weight (:data:`bellopt.design.recommend.CRITERIA`).
    limits : dict
        Limit key -> bound (:data:`bellopt.design.recommend.LIMIT_KEYS`), in the
        criterion's unit.
    robust_open_loop : bool
        Compute the robust open-loop launch for the best candidates (default: when
        the objective is robustness).
    min_margin : tuple of float
        ``(lr, torque)``, m and N m: the smallest from-rest robustness margins a design
        must have (``[target]`` ``min_margin_lr``, ``min_margin_torque``; 0: no requirement).
    notes : tuple of str
        One line per deprecated key the file used (read under its current name); the
        CLI prints each as a ``note:``.
    """

    name: str
    bell: Bell
    lr: Range
    torque: Range
    schemes: tuple
    description: str = ""
    motor: MotorLimits = field(default_factory=MotorLimits)
    objective: str = "shortest_launch"
    candidates: int = 3
    optimise_launch: bool = True
    settled_at: float = DEFAULT_AT["settled"]
    perceived_at: float = DEFAULT_AT["perceived"]
    figures: bool = True
    source: str = ""
    path: Path | None = None
    uncertainty: UncertaintySet = field(default_factory=UncertaintySet)
    plants: int = 64
    seed: int = 0
    belfry: object = None
    bell_note: str = ""
    bell_sources: dict = field(default_factory=dict)
    quadratic: object = None
    weights: dict = field(default_factory=dict)
    limits: dict = field(default_factory=dict)
    robust_open_loop: bool = False
    min_margin: tuple = (0.0, 0.0)
    notes: tuple = ()

    @property
    def wants_loads(self) -> bool:
        """True if the design table gets the load columns (a ``[belfry]`` table or a load objective)."""
        return self.belfry is not None or self.objective == "smallest_horizontal_load"

    def __post_init__(self):
        if self.quadratic is None:
            object.__setattr__(self, "quadratic", QuadraticLaunch.for_bell(self.bell))


# -- schema ----------------------------------------------------------------
_NUM = (int, float)
_SCHEMA = {
    "": {"name": str, "description": str},
    "bell": None,  # Bell fields plus "file"; checked separately
    "uncertainty": None,  # ranges plus "plants", "seed"; checked separately
    "belfry": None,  # limits and tower modes; checked by bellopt.loads.belfry
    "design": {"lr": (_NUM, list), "lr_step": _NUM, "torque": (_NUM, list), "torque_step": _NUM},
    "motor": {"amax": _NUM, "amin": _NUM, "braking": bool, "quadratic_D1": _NUM,
              "quadratic_D2": _NUM, "sensor": str, "zone_deg": _NUM, "zone": _NUM,
              "profile": str, "switch_noise": _NUM, "hold_settled": bool},
    "target": {"schemes": list, "min_margin_lr": _NUM, "min_margin_torque": _NUM},
    "objective": {"minimise": str, "maximise": str, "candidates": int, "weights": dict,
                  **{k: _NUM for k in LIMIT_KEYS}},
    "outputs": {"optimise_launch": bool, "figures": bool, "settled_at": _NUM,
                "perceived_at": _NUM, "robust_open_loop": bool},
}
_OBJECTIVE_WORDS = {("minimise", "launch_time"): "shortest_launch",
                    ("minimise", "motor_torque"): "smallest_motor",
                    ("minimise", "impact_energy"): "smallest_impact_energy",
                    ("minimise", "horizontal_load"): "smallest_horizontal_load",
                    ("maximise", "robustness"): "largest_robustness"}
#: How each objective is written in problem files (``minimise = "launch_time"``): the one
#: name outputs use for it.
OBJECTIVE_TEXT = {v: f"{k[0]} {k[1]}" for k, v in _OBJECTIVE_WORDS.items()}


#: Deprecated problem-file keys: (table, old key) -> the key they are read as.
DEPRECATED_KEYS = {("target", "min_margin_T"): "min_margin_torque",
                   ("objective", "min_stability_margin_T"): "min_stability_margin_torque",
                   ("objective.weights", "stability_margin_T"): "stability_margin_torque"}


def _current_keys(data: dict, where: str):
    """``data`` with every deprecated key of :data:`DEPRECATED_KEYS` under its current name,
    and one note per such key. Giving a key under both names is a :class:`ProblemError`."""
    data = dict(data)
    notes = []
    for (table, old), new in DEPRECATED_KEYS.items():
        parts = table.split(".")
        tab = data
        for part in parts:
            tab = tab.get(part) if isinstance(tab, dict) else None
        if not isinstance(tab, dict) or old not in tab:
            continue
        if new in tab:
            raise ProblemError(f"{where}: [{table}] gives both {old} and {new}; keep {new} "
                               f"({old} is its deprecated name)")
        node = data
        for part in parts:  # copies on the way down: the caller's tables stay as they were
            child = dict(node[part])
            node[part] = child
            node = child
        node[new] = node.pop(old)
        notes.append(f"{where}: [{table}] {old} is deprecated; read as {new} (rename it in "
                     "the file)")
    return data, tuple(notes)


def _type_name(t):
    ts = t if isinstance(t, tuple) else (t,)
    names = []
    for x in ts:
        if isinstance(x, tuple):
            names.append("number")
        else:
            names.append({str: "string", bool: "true/false", int: "integer", list: "list",
                          float: "number"}[x])
    return " or ".join(dict.fromkeys(names))


def _check_type(where, key, value, t):
    ts = t if isinstance(t, tuple) else (t,)
    flat = []
    for x in ts:
        flat.extend(x if isinstance(x, tuple) else (x,))
    ok = isinstance(value, tuple(flat)) and not (isinstance(value, bool) and bool not in flat)
    if not ok:
        raise ProblemError(f"{where}: {key} must be a {_type_name(t)}, got {value!r}")


def _range(where, key, value, step, default_step, lo_phys, hi_phys, unit):
    if isinstance(value, list):
        if len(value) != 2 or not all(isinstance(v, _NUM) and not isinstance(v, bool)
                                      for v in value):
            raise ProblemError(f"{where}: {key} must be a number or [low, high] in {unit}, "
                               f"got {value!r}")
        lo, hi = float(value[0]), float(value[1])
    else:
        lo = hi = float(value)
    step = default_step if step is None else float(step)
    for v in (lo, hi):
        if not math.isfinite(v) or not lo_phys <= v < hi_phys:
            raise ProblemError(f"{where}: {key} = {v!r} {unit} is outside the allowed range "
                               f"[{lo_phys:g}, {hi_phys:g}) {unit}")
    if hi < lo:
        raise ProblemError(f"{where}: {key} = [{lo:g}, {hi:g}] is reversed (low > high)")
    if not (math.isfinite(step) and step > 0):
        raise ProblemError(f"{where}: {key}_step must be a positive number of {unit}, "
                           f"got {step!r}")
    return Range(lo, hi, step)


def load_problem(path) -> Problem:
    """Read and validate a problem file.

    Parameters
    ----------
    path : str or path-like
        The TOML file (see the user guide, 'Problem files').

    Returns
    -------
    Problem

    Raises
    ------
    ProblemError
        Naming the file, the key and what is allowed.
    """
    path = Path(path)
    where = str(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise ProblemError(f"{where}: no such problem file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ProblemError(f"{where}: cannot read ({exc})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ProblemError(f"{where}: not valid TOML ({exc})") from None
    return problem_from_dict(data, where=where, source=text, path=path)


def problem_from_dict(data: dict, *, where: str = "<problem>", source: str = "",
                      path: Path | None = None) -> Problem:
    """Validate a problem given as a dict (the parsed TOML)."""
    data, notes = _current_keys(data, where)
    # The tables are checked in this order: the first error found is the one reported.
    _check_keys(data, where)
    bell_file = _bell(data.get("bell", {}), where, path)
    lr, torque = _design(data.get("design", {}), where, bell_file.bell)
    motor = data.get("motor", {})
    bell = _with_drive(bell_file.bell, motor, where)
    motor_limits = _motor_limits(motor, where)
    quad = _quadratic(motor, bell, where)
    target = data.get("target", {})
    schemes = _schemes(target, where)
    min_margin = _min_margin(target, where)
    obj = data.get("objective", {})
    objective = _objective(obj, where)
    candidates = obj.get("candidates", 3)
    if not 1 <= candidates <= 50:
        raise ProblemError(f"{where}: objective.candidates must be 1..50, got {candidates!r}")
    weights = _weights(obj, where)
    limits = _limits(obj, where)
    out = data.get("outputs", {})
    settled_at = _judged_at(out, "settled", where)
    perceived_at = _judged_at(out, "perceived", where)
    name = data.get("name") or (path.stem if path else "problem")
    if not name.replace("_", "").replace("-", "").isalnum():
        raise ProblemError(f"{where}: name {name!r} may hold only letters, digits, - and _")
    unc = _uncertainty(data.get("uncertainty"), where, bell, lr, path)
    belfry = _belfry(data, where)
    return Problem(name=name, description=data.get("description", ""), bell=bell, lr=lr,
                   torque=torque, motor=motor_limits, schemes=tuple(schemes), objective=objective,
                   candidates=int(candidates), optimise_launch=out.get("optimise_launch", True),
                   settled_at=settled_at, perceived_at=perceived_at,
                   figures=out.get("figures", True), source=source, path=path,
                   uncertainty=unc.uset, plants=unc.plants, seed=unc.seed, belfry=belfry,
                   bell_note=bell_file.note, bell_sources=bell_file.sources, quadratic=quad,
                   weights={k: float(v) for k, v in weights.items()}, limits=limits,
                   robust_open_loop=out.get("robust_open_loop",
                                            objective == "largest_robustness"),
                   min_margin=min_margin, notes=notes)


def _check_keys(data: dict, where: str) -> None:
    """Every key known and of its type; every table a table."""
    for key, value in data.items():
        if key in _SCHEMA and key != "":
            if not isinstance(value, dict):
                raise ProblemError(f"{where}: [{key}] must be a table")
        elif key not in _SCHEMA[""]:
            allowed = sorted(set(_SCHEMA[""]) | {f"[{k}]" for k in _SCHEMA if k})
            raise ProblemError(f"{where}: unknown key {key!r}; allowed: {', '.join(allowed)}")
        else:
            _check_type(where, key, value, _SCHEMA[""][key])
    for table, spec in _SCHEMA.items():
        if not table or spec is None:
            continue
        for key, value in data.get(table, {}).items():
            if key not in spec:
                raise ProblemError(f"{where}: unknown key {key!r} in [{table}]; allowed: "
                                   f"{', '.join(spec)}")
            _check_type(where, f"{table}.{key}", value, spec[key])


def _design(design: dict, where: str, bell: Bell) -> tuple[Range, Range]:
    """The ``[design]`` table: the ``l_r`` and ``T`` ranges."""
    if "lr" not in design or "torque" not in design:
        raise ProblemError(f"{where}: [design] needs lr (m) and torque (N m)")
    lr = _range(where, "design.lr", design["lr"], design.get("lr_step"), 0.01,
                -10.0, bell.L, "m")
    torque = _range(where, "design.torque", design["torque"], design.get("torque_step"), 12.5,
                    0.0, math.inf, "N m")
    return lr, torque


def _with_drive(bell: Bell, motor: dict, where: str) -> Bell:
    """The bell with the ``[motor]`` table's drive zone and profile (parameters of the model)."""
    drive = {k: motor[k] for k in MOTOR_KEYS if k in motor}
    if not drive:
        return bell
    try:
        return dataclasses.replace(bell, **motor_fields(drive, f"{where} [motor]"))
    except ParameterError as exc:
        raise ProblemError(str(exc)) from None


def _motor_limits(motor: dict, where: str) -> MotorLimits:
    """The ``[motor]`` table's amplitude bounds and sensor."""
    amax = motor.get("amax")
    amin = float(motor.get("amin", 0.0))
    braking = motor.get("braking", False)
    if amax is not None and not (math.isfinite(amax) and amax > 0):
        raise ProblemError(f"{where}: motor.amax must be a positive number of N m, got {amax!r}")
    if not math.isfinite(amin) or (amin < 0 and not braking):
        raise ProblemError(f"{where}: motor.amin = {amin!r} N m: negative amplitudes (braking) "
                           "need motor.braking = true")
    if amax is not None and amin >= amax:
        raise ProblemError(f"{where}: motor.amin ({amin:g}) must be below motor.amax ({amax:g})")
    sensor = motor.get("sensor", "none")
    if sensor not in SENSORS:
        raise ProblemError(f"{where}: motor.sensor = {sensor!r} is not known; allowed: "
                           f"{', '.join(repr(x) for x in SENSORS)}")
    noise = motor.get("switch_noise")
    if noise is not None and not (math.isfinite(noise) and noise >= 0):
        raise ProblemError(f"{where}: motor.switch_noise must be a number of s >= 0, got "
                           f"{noise!r}")
    hold = motor.get("hold_settled", False)
    if (noise is not None or hold) and sensor == "none":
        raise ProblemError(f"{where}: motor.switch_noise and motor.hold_settled describe the "
                           "drive's zone switch: they need motor.sensor = 'zone-switch' (or an "
                           "encoder)")
    return MotorLimits(amax=None if amax is None else float(amax), amin=amin, braking=braking,
                       sensor=sensor, switch_noise=None if noise is None else float(noise),
                       hold_settled=hold)


def _quadratic(motor: dict, bell: Bell, where: str) -> QuadraticLaunch:
    """The quadratic launch: ``[motor]`` ``quadratic_D1``, ``quadratic_D2``, else the bell's."""
    quad = QuadraticLaunch.for_bell(bell)
    if "quadratic_D1" in motor or "quadratic_D2" in motor:
        try:
            quad = QuadraticLaunch(D1=float(motor.get("quadratic_D1", quad.D1)),
                                   D2=float(motor.get("quadratic_D2", quad.D2)))
        except ParameterError as exc:
            raise ProblemError(f"{where}: [motor]: {exc}") from None
    return quad


def _schemes(target: dict, where: str) -> list:
    """The ``[target]`` table's schemes: one or more ringing schemes, none twice."""
    schemes = target.get("schemes")
    if not schemes:
        raise ProblemError(f"{where}: [target] needs schemes = [...], one or more of "
                           f"{', '.join(SCHEMES)}")
    for s in schemes:
        if s not in SCHEMES or s in ("other",):
            raise ProblemError(f"{where}: target.schemes: {s!r} is not a ringing scheme; "
                               f"allowed: {', '.join(x for x in SCHEMES if x != 'other')}")
    if len(set(schemes)) != len(schemes):
        raise ProblemError(f"{where}: target.schemes lists a scheme twice")
    return schemes


def _min_margin(target: dict, where: str) -> tuple:
    """``(lr, torque)``: the ``[target]`` table's smallest robustness margins."""
    min_margin = []
    for key, unit in (("min_margin_lr", "m"), ("min_margin_torque", "N m")):
        v = target.get(key, 0.0)
        if not (math.isfinite(v) and v >= 0):
            raise ProblemError(f"{where}: target.{key} must be a number of {unit} >= 0, "
                               f"got {v!r}")
        min_margin.append(float(v))
    return tuple(min_margin)


def _objective(obj: dict, where: str) -> str:
    """The objective the ``[objective]`` table names (``minimise`` or ``maximise``)."""
    words = [(k, obj[k]) for k in ("minimise", "maximise") if k in obj]
    if len(words) > 1:
        raise ProblemError(f"{where}: [objective] takes one of minimise or maximise, not both")
    objective = "shortest_launch"
    if words:
        objective = _OBJECTIVE_WORDS.get(words[0])
        if objective is None:
            allowed = [f"{k} = \"{v}\"" for k, v in _OBJECTIVE_WORDS]
            raise ProblemError(f"{where}: objective.{words[0][0]} = {words[0][1]!r} is not "
                               f"known; allowed: {', '.join(allowed)}")
    return objective


def _weights(obj: dict, where: str) -> dict:
    """The ``[objective.weights]`` table: criterion -> weight >= 0."""
    weights = dict(obj.get("weights", {}))
    for k, v in weights.items():
        if k not in CRITERIA:
            raise ProblemError(f"{where}: unknown key {k!r} in [objective.weights]; allowed: "
                               f"{', '.join(CRITERIA)}")
        if isinstance(v, bool) or not isinstance(v, _NUM) or not (math.isfinite(v) and v >= 0):
            raise ProblemError(f"{where}: objective.weights.{k} must be a number >= 0, "
                               f"got {v!r}")
    return weights


def _limits(obj: dict, where: str) -> dict:
    """The ``[objective]`` table's limits: limit key -> finite bound."""
    limits = {k: float(obj[k]) for k in LIMIT_KEYS if k in obj}
    for k, v in limits.items():
        if not math.isfinite(v):
            raise ProblemError(f"{where}: objective.{k} must be a finite number, got {v!r}")
    return limits


def _judged_at(out: dict, judge: str, where: str) -> float:
    """The ``[outputs]`` table's judging time of the ``judge`` diagram, s."""
    key = f"{judge}_at"
    v = float(out.get(key, DEFAULT_AT[judge]))
    if not (math.isfinite(v) and 0 < v <= 36000):
        raise ProblemError(f"{where}: outputs.{key} must be in (0, 36000] s, got {v!r}")
    return v


def _belfry(data: dict, where: str):
    """The ``[belfry]`` table as a Belfry, or None."""
    if "belfry" not in data:
        return None
    try:
        return belfry_from_table(data["belfry"], where)
    except ParameterError as exc:
        raise ProblemError(str(exc)) from None

@dataclass(frozen=True)
class _Uncertainty:
    """What an ``[uncertainty]`` table gives: the set, how many plants to draw, the seed."""

    uset: UncertaintySet
    plants: int
    seed: int


def _uncertainty(table, where: str, bell: Bell, lr: Range, path: Path | None = None):
    """The ``[uncertainty]`` table as an :class:`_Uncertainty` (checked against the bell
    at both ends of the ``lr`` range)."""
    if table is None:
        uset, plants, seed = UncertaintySet(), 64, 0
    else:
        table = dict(table)
        plants, seed = table.pop("plants", 64), table.pop("seed", 0)
        if "file" in table:  # e.g. the uncertainty.toml of 'bellopt identify'
            f = Path(table.pop("file"))
            if not f.is_absolute() and path is not None:
                f = Path(path).parent / f
            if table:
                raise ProblemError(f"{where}: [uncertainty] takes either file or ranges, "
                                   f"not both")
            try:
                table = UncertaintySet.load(f, where=f"{where}: uncertainty.file").mapping
            except ParameterError as exc:
                raise ProblemError(str(exc)) from None
        for key, v in (("plants", plants), ("seed", seed)):
            if isinstance(v, bool) or not isinstance(v, int) or v < (1 if key == "plants" else 0):
                raise ProblemError(f"{where}: uncertainty.{key} must be an integer >= "
                                   f"{1 if key == 'plants' else 0}, got {v!r}")
        if plants > MAX_PLANTS:
            raise ProblemError(f"{where}: uncertainty.plants must be at most {MAX_PLANTS}, "
                               f"got {plants}")
        try:
            uset = UncertaintySet.from_table(table)
        except ParameterError as exc:
            raise ProblemError(f"{where}: {exc}") from None
    for v in (lr.lo, lr.hi):
        try:
            uset.check(bell, v)
        except ParameterError as exc:
            raise ProblemError(f"{where}: [uncertainty] at lr = {v:g} m: {exc}") from None
    return _Uncertainty(uset, plants, seed)


def _bell(table: dict, where: str, path: Path | None) -> BellFile:
    """The ``[bell]`` table: empty (the reference bell), ``file`` plus overrides, or a
    bell given inline (complete, or with ``base`` / ``scale_from``: see :func:`bell_from_table`).
    """
    allowed = {f.name for f in fields(Bell)} | {"file", "alpha_deg", "base", "scale_from",
                                                 "scale"}
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise ProblemError(f"{where}: unknown key(s) {', '.join(unknown)} in [bell]; allowed: "
                           f"{', '.join(sorted(allowed))}")
    if not table:
        return BellFile(bell=heart_of_lodz(), where=f"{where} [bell]",
                        provenance={k: "the reference bell" for k in PROVENANCE_FIELDS})
    if "file" not in table:
        try:
            return bell_from_table(table, where=f"{where} [bell]",
                                   name=path.stem if path else "bell")
        except ParameterError as exc:
            raise ProblemError(str(exc)) from None
    f = Path(table["file"])
    if not f.is_absolute() and path is not None:
        f = path.parent / f
    try:
        src = read_bell(f)
    except ParameterError as exc:
        raise ProblemError(f"{where}: bell.file: {exc}") from None
    for key in ("base", "scale_from", "scale"):
        if key in table:
            raise ProblemError(f"{where}: [bell] {key} belongs in the bell file, not next to "
                               "file = ...")
    try:
        overrides = alpha_in_radians({k: v for k, v in table.items() if k != "file"},
                                     f"{where}: [bell]")
    except ParameterError as exc:
        raise ProblemError(str(exc)) from None
    try:
        bell = src.bell.replace(**overrides) if overrides else src.bell
    except ParameterError as exc:
        raise ProblemError(f"{where}: [bell]: {exc}") from None
    prov = {k: v for k, v in src.provenance.items() if k not in overrides}
    prov.update({k: "given in the problem file" for k in overrides})
    return dataclasses.replace(src, bell=bell,
                               given=tuple(dict.fromkeys((*src.given, *overrides))),
                               borrowed=tuple(k for k in src.borrowed if k not in overrides),
                               provenance=prov)
