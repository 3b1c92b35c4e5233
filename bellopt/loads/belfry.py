"""The ``[belfry]`` table of a design problem: load limits and the tower's modes.

Parsed and validated here (:func:`belfry_from_table`), applied to a design table by
:func:`design_load_columns`. Units: forces in kN (``max_horizontal``, ``max_vertical``) or
as factors of the weight (``max_horizontal_factor``, ``max_vertical_factor``), sway in mm,
frequency margin dimensionless (docs/guide/loads.md).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..params import ParameterError
from .analysis import TowerMode, analyse_loads, tower_response

__all__ = ["Belfry", "belfry_from_table", "DEFAULT_FREQUENCY_MARGIN", "LOAD_DESIGN_COLUMNS",
           "design_load_columns", "limit_violations"]

#: Default smallest relative distance between a harmonic ``k f`` (k = 1..6) and a tower
#: mode's frequency. With the damping ratios of masonry towers (1-3 %) the dynamic
#: amplification at a relative detuning ``d`` is about ``1 / (2 d)`` (``d >> zeta``):
#: 5 at ``d = 0.1``, against 17-50 at resonance; a 10 % margin also covers the spread of a
#: tower's identified frequency (several per cent with temperature and the bells' mass).
DEFAULT_FREQUENCY_MARGIN = 0.1

#: Columns the loads add to a design table (units: docs/guide/loads.md).
LOAD_DESIGN_COLUMNS = ("peak_horizontal_kN", "peak_vertical_kN", "min_vertical_kN",
                       "horizontal_factor", "vertical_factor", "launch_peak_horizontal_kN",
                       "launch_peak_vertical_kN", "period", "peak_motor_power_W",
                       "rms_motor_torque_launch", "rms_motor_torque_settled",
                       "energy_per_hour_kWh", "sway_mm", "frequency_margin", "belfry_ok",
                       "belfry_violations")

_KEYS = {"max_horizontal": "kN", "max_vertical": "kN", "max_horizontal_factor": "x weight",
         "max_vertical_factor": "x weight", "max_sway": "mm", "frequency_margin": "",
         "modes": ""}


@dataclass(frozen=True)
class Belfry:
    """Limits on a design's loads and the tower they act on.

    Attributes
    ----------
    max_horizontal, max_vertical : float or None
        Largest peak ``|H|`` and peak ``V`` (launch and settled), kN.
    max_horizontal_factor, max_vertical_factor : float or None
        The same as factors of the weight ``(M + m) g``.
    modes : tuple of TowerMode
    max_sway : float or None
        Largest sway of any mode (steady or during the launch), mm; needs modes.
    frequency_margin : float
        Smallest allowed ``|k f - f_n| / f_n`` (k = 1..6) to any mode; applied when modes are given.
    """

    max_horizontal: float | None = None
    max_vertical: float | None = None
    max_horizontal_factor: float | None = None
    max_vertical_factor: float | None = None
    modes: tuple = ()
    max_sway: float | None = None
    frequency_margin: float = DEFAULT_FREQUENCY_MARGIN


def _mode(where, i, v) -> TowerMode:
    try:
        if isinstance(v, dict):
            unknown = set(v) - {"frequency", "damping", "mass", "direction"}
            if unknown:
                raise ParameterError(f"unknown key(s) {sorted(unknown)}; allowed: frequency (Hz), "
                                     f"damping, mass (kg), direction")
            return TowerMode(frequency=v.get("frequency", math.nan),
                             damping=v.get("damping", math.nan), mass=v.get("mass", math.nan),
                             direction=v.get("direction", "horizontal"))
        if isinstance(v, list) and len(v) in (3, 4):
            return TowerMode(*v)
        raise ParameterError("must be {frequency = Hz, damping = ratio, mass = kg} or "
                             "[Hz, ratio, kg]")
    except (ParameterError, TypeError) as exc:
        raise ParameterError(f"{where}: belfry.modes[{i}]: {exc}") from None


def belfry_from_table(table: dict, where: str) -> Belfry:
    """Validate a ``[belfry]`` table.

    Parameters
    ----------
    table : dict
        The parsed TOML table.
    where : str
        The file, for messages.

    Returns
    -------
    Belfry

    Raises
    ------
    ParameterError
        On an unknown key (e.g. a limit given in other units: ``max_horizontal_N``), a
        non-positive limit, a bad mode or ``max_sway`` without modes.
    """
    if not isinstance(table, dict):
        raise ParameterError(f"{where}: [belfry] must be a table")
    for k in table:
        if k not in _KEYS:
            allowed = ", ".join(f"{n} ({u})" if u else n for n, u in _KEYS.items())
            raise ParameterError(f"{where}: unknown key {k!r} in [belfry]; allowed: {allowed}")
    vals = {}
    for k in ("max_horizontal", "max_vertical", "max_horizontal_factor", "max_vertical_factor",
              "max_sway", "frequency_margin"):
        if k in table:
            v = table[k]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
                    or v <= 0:
                unit = _KEYS[k]
                raise ParameterError(f"{where}: belfry.{k} must be a positive number"
                                     f"{' of ' + unit if unit else ''}, got {v!r}")
            vals[k] = float(v)
    if vals.get("max_horizontal_factor", 0) > 50 or vals.get("max_vertical_factor", 0) > 50:
        raise ParameterError(f"{where}: belfry.max_*_factor is a factor of the weight (e.g. 0.5); "
                             f"a value above 50 looks like a force: use max_horizontal / "
                             f"max_vertical in kN")
    modes = table.get("modes", [])
    if not isinstance(modes, list):
        raise ParameterError(f"{where}: belfry.modes must be a list of modes")
    modes = tuple(_mode(where, i, v) for i, v in enumerate(modes))
    if "max_sway" in vals and not modes:
        raise ParameterError(f"{where}: belfry.max_sway needs the tower's modes (belfry.modes)")
    return Belfry(modes=modes, **vals)


def limit_violations(row: dict, belfry: Belfry | None) -> list:
    """The limits a design's load figures break, as short strings (empty: none).

    Parameters
    ----------
    row : dict
        Figures with the keys of :data:`LOAD_DESIGN_COLUMNS` (kN, factors, mm).
    belfry : Belfry or None

    Returns
    -------
    list of str
    """
    if belfry is None:
        return []
    out = []
    peak_h = max(row["peak_horizontal_kN"], row["launch_peak_horizontal_kN"])
    peak_v = max(row["peak_vertical_kN"], row["launch_peak_vertical_kN"])
    w = row["peak_horizontal_kN"] / row["horizontal_factor"] if row["horizontal_factor"] else math.nan
    checks = [("max_horizontal", peak_h, belfry.max_horizontal, "kN"),
              ("max_vertical", peak_v, belfry.max_vertical, "kN"),
              ("max_horizontal_factor", peak_h / w, belfry.max_horizontal_factor, "x"),
              ("max_vertical_factor", peak_v / w, belfry.max_vertical_factor, "x"),
              ("max_sway", row["sway_mm"], belfry.max_sway, "mm")]
    for name, v, lim, unit in checks:
        if lim is not None and not (v <= lim):
            out.append(f"{name} {v:.3g} > {lim:g} {unit}")
    if belfry.modes and not (row["frequency_margin"] >= belfry.frequency_margin):
        out.append(f"frequency_margin {row['frequency_margin']:.3g} < {belfry.frequency_margin:g}")
    return out


def design_load_columns(bell, lr: float, T: float, *, schedule=None, at: float,
                        belfry: Belfry | None) -> dict:
    """The load columns of one design (a run from rest with its launch).

    Parameters
    ----------
    bell : Bell
    lr, T : float
        m, N m.
    schedule : Schedule or str, optional
        The design's launch (default constant drive).
    at : float
        End of the run, s (the settled window is its last 120 s).
    belfry : Belfry or None
        Tower modes and limits.

    Returns
    -------
    dict
        The keys of :data:`LOAD_DESIGN_COLUMNS`.
    """
    modes = belfry.modes if belfry is not None else ()
    a = analyse_loads(bell, lr=lr, torque=T, launch=schedule, at=at, tower=())
    tower = ()
    if modes and a.settled:
        tower = tuple(tower_response(m, a.harmonics, a.launch_loads, a.weight) for m in modes)
    sway = max((max(r.steady_sway, r.launch_sway) for r in tower), default=math.nan)
    margin = min((r.frequency_margin for r in tower), default=math.nan)
    row = {"peak_horizontal_kN": a.peak_horizontal / 1e3, "peak_vertical_kN": a.peak_vertical / 1e3,
           "min_vertical_kN": a.min_vertical / 1e3, "horizontal_factor": a.horizontal_factor,
           "vertical_factor": a.vertical_factor,
           "launch_peak_horizontal_kN": a.launch_peak_horizontal / 1e3,
           "launch_peak_vertical_kN": a.launch_peak_vertical / 1e3, "period": a.period,
           "peak_motor_power_W": a.motor.peak_power,
           "rms_motor_torque_launch": a.motor.rms_torque_launch,
           "rms_motor_torque_settled": a.motor.rms_torque_settled,
           "energy_per_hour_kWh": a.motor.energy_per_hour / 3.6e6,
           "sway_mm": sway if modes else math.nan, "frequency_margin": margin}
    bad = limit_violations(row, belfry)
    if modes and not a.settled:
        bad.append("unsettled: no steady sway")
    row["belfry_ok"] = not bad
    row["belfry_violations"] = "; ".join(bad)
    return row
