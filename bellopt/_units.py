"""The unit of every field name bellopt writes.

One name means one quantity everywhere (problem files, tables, JSON
reports), so one table of names gives the units of every output:
:func:`units_of` lists those of a JSON object's keys (written as its
``units`` entry), :func:`units_of_columns` those of a table's columns
(written as the sidecar ``NAME.units.json``). Names not listed are
dimensionless: counts, shares (0..1), ratios, flags, text and scheme names.
"""
from __future__ import annotations

__all__ = ["UNITS", "unit", "units_of", "units_of_columns"]

#: Unit of each field name (SI; angles in rad).
UNITS = {
    # lengths, m
    "lr": "m", "L": "m", "l": "m", "l_c": "m", "free_lr": "m",
    "margin_lr": "m", "robustness_margin_lr": "m", "stability_margin_lr": "m",
    # torques, N m
    "torque": "N m", "amax": "N m", "amin": "N m", "amplitude": "N m",
    "amplitudes": "N m", "peak_torque": "N m", "peak_motor_torque": "N m",
    "worst_peak_torque": "N m", "hold_torque": "N m", "margin_torque": "N m",
    "robustness_margin_torque": "N m", "stability_margin_torque": "N m",
    "target_amplitude": "N m",
    # times, s
    "t": "s", "t_start": "s", "t_end": "s", "at": "s", "window": "s", "time": "s",
    "period": "s", "half_period": "s", "duration": "s", "time_limit": "s", "hold_time": "s",
    "first_time": "s", "reach_time": "s", "launch_time": "s", "solve_time": "s",
    "median": "s", "p95": "s", "worst": "s", "nominal": "s", "decision_time_median": "s",
    "decision_time_max": "s", "decision_median": "s", "decision_max": "s", "settled_at": "s",
    "perceived_at": "s", "t_max": "s", "node_dt": "s", "limit_s": "s", "sigma_impact": "s",
    # energies, J
    "energy_needed": "J", "energy_per_pass": "J", "motor_energy": "J",
    "max_energy_dissipated": "J", "energy_dissipated": "J",
    # angles and angular velocities
    "phi1": "rad", "phi2": "rad", "alpha": "rad", "bell_amplitude": "rad",
    "clapper_amplitude": "rad", "bell_angle": "rad", "clapper_angle": "rad",
    "w1": "rad/s", "w2": "rad/s", "bell_velocity": "rad/s", "clapper_velocity": "rad/s",
    # forces on the bearings, N; impulses, N s; power, W; tower
    "horizontal": "N", "vertical": "N", "weight": "N", "peak_horizontal": "N",
    "peak_vertical": "N", "min_vertical": "N", "launch_peak_horizontal": "N",
    "launch_peak_vertical": "N", "launch_min_vertical": "N", "harmonics_horizontal": "N",
    "harmonics_vertical": "N", "impulses": "N s", "impulse": "N s", "motor_reaction": "N m",
    "peak_motor_power": "W", "energy_per_hour": "J", "frequency": "Hz", "modal_mass": "kg",
    "sway": "m", "max_sway": "mm",
    # bell fields
    "M": "kg", "m": "kg", "B_b": "kg m^2", "B_c": "kg m^2", "D_b": "N m s", "D_c": "N m s",
    "g": "m/s^2", "motor_zone": "rad", "motor_wavenumber": "1/rad",
}

#: Name prefixes and suffixes that carry a unit (checked after :data:`UNITS`).
_PREFIX = (("transient", "s"), ("rms_motor_torque", "N m"), ("t_", "s"), ("wall", "s"), ("sweep_time", "s"),
           ("timings", "s"))
_SUFFIX = (("_time", "s"), ("_wall", "s"), ("_s", "s"), ("_worst", "s"), ("_p95", "s"),
           ("_median", "s"), ("_energy", "J"), ("_torque", "N m"), ("_kN", "kN"), ("_mm", "mm"),
           ("_W", "W"), ("_kWh", "kWh"), ("_Hz", "Hz"))
_DIMENSIONLESS_SUFFIX = ("_share", "_status", "_scheme", "_schemes", "_message", "_ratio")


def unit(name: str) -> str | None:
    """The unit of the field ``name``, or None (dimensionless or text)."""
    if name in UNITS:
        return UNITS[name]
    for tail in ("_before", "_after", "_min", "_max", "_nominal", "_assumed", "_learnt"):
        if name.endswith(tail) and name[: -len(tail)] in UNITS:
            return UNITS[name[: -len(tail)]]
    if name.startswith(("scheme", "on_target", "n_", "ratio")) or \
            name.endswith(_DIMENSIONLESS_SUFFIX) or "_over_" in name:
        return None
    for p, u in _PREFIX:
        if name.startswith(p):
            return u
    for s, u in _SUFFIX:
        if name.endswith(s):
            return u
    if name.startswith(("torque_min_", "torque_max_")):
        return "N m"
    return None


def units_of(obj) -> dict:
    """The units of every key (at any depth) of a JSON-ready object that has one.

    Parameters
    ----------
    obj : dict or list

    Returns
    -------
    dict
        ``{key: unit}``, sorted by key.
    """
    found = {}

    def rec(o):
        if isinstance(o, dict):
            for k, v in o.items():
                u = unit(str(k))
                if u is not None:
                    found[str(k)] = u
                rec(v)
        elif isinstance(o, list):
            for v in o:
                rec(v)

    rec(obj)
    return dict(sorted(found.items()))


def units_of_columns(columns) -> dict:
    """``{column: unit}`` for every column of a table (``"1"`` for dimensionless ones).

    Parameters
    ----------
    columns : list of str

    Returns
    -------
    dict
    """
    return {str(c): unit(str(c)) or "1" for c in columns}
