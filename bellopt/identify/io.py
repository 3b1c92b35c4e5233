"""Writing an identification: the bell, its ``[uncertainty]`` table and the report."""
from __future__ import annotations

import json
import math
from dataclasses import fields
from pathlib import Path

from .._io import write_atomic, write_json
from .._units import unit
from ..params import PROVENANCE_FIELDS
from .fit import IdentifyResult

__all__ = ["bell_toml", "uncertainty_toml", "write_identification"]


def bell_toml(res: IdentifyResult, prior_sources: dict | None = None) -> str:
    """The identified bell as TOML text (every field, the provenance of each in a comment
    and in a ``[provenance]`` table, which :func:`~bellopt.params.read_bell` reads).

    Parameters
    ----------
    res : IdentifyResult
    prior_sources : dict, optional
        Where the prior's values came from (:attr:`~bellopt.params.BellFile.sources`):
        the provenance of a value not fitted says so after "prior".

    Returns
    -------
    str
    """
    prior_sources = prior_sources or {}
    lines = [f"# Identified by 'bellopt identify' from {res.recording.source} "
             f"({res.experiment}); status {res.status}.",
             f"# Yoke offset of the recording: lr = {res.lr!r} m"
             + (f"; delivered over commanded torque: {res.torque_gain!r}"
                if res.torque_gain is not None else ""),
             "[bell]"]
    prov = ["", "[provenance]"]
    for f in fields(res.bell):
        v = getattr(res.bell, f.name)
        text = json.dumps(v) if isinstance(v, str) else repr(v)
        if f.name in res.fitted:
            lo, hi = res.intervals[f.name]
            note = f"fitted, 95 % interval [{lo:.6g}, {hi:.6g}]"
        elif f.name in res.kept:
            note = f"prior ({res.kept[f.name]})"
        elif f.name == "name":
            note = ""
        else:
            note = "prior (not fitted)"
        if note and f.name in PROVENANCE_FIELDS:
            prov.append(f"{f.name} = {json.dumps(_provenance(res, f.name, note, prior_sources))}")
        if unit(f.name) == "rad":  # angles also in degrees, as users measure them
            note += f"; {math.degrees(v):.6g} deg"
        lines.append(f"{f.name} = {text}" + (f"  # {note}" if note else ""))
    return "\n".join(lines + prov) + "\n"


def _provenance(res: IdentifyResult, name: str, note: str, prior_sources: dict) -> str:
    """The ``[provenance]`` entry of one value: fitted to which recording, or the prior's
    own provenance."""
    if note.startswith("fitted"):
        return note.replace("fitted", f"fitted to {Path(res.recording.source).name}", 1)
    src = prior_sources.get(name, "")
    # a prior that was itself identified: its own origin, not "prior" twice
    src = src.removeprefix("prior (not fitted)").removeprefix(", ")
    return f"{note}, {src}" if src else note


def uncertainty_toml(res: IdentifyResult) -> str:
    """The fit's 95 % intervals as an ``[uncertainty]`` table.

    Readable by ``--uncertainty FILE.toml`` of ``optimize`` and ``compare-launch``
    and by a problem file's ``[uncertainty] file = ...``; relative half-widths,
    ``lr`` in m. A half-width of 1 or more (relative) cannot be an uncertainty
    range and is left out with a comment.

    Parameters
    ----------
    res : IdentifyResult

    Returns
    -------
    str
    """
    lines = ["# 95 % confidence intervals of the identification, as half-widths (relative;",
             "# lr in m). Parameters left at their prior have no range here; add one for",
             "# any you are unsure of."]
    for p, why in res.kept.items():
        lines.append(f"# {p}: kept at its prior ({why})")
    lines.append("[uncertainty]")
    for p, hw in res.uncertainty_ranges().items():
        if p != "lr" and hw >= 1:
            lines.append(f"# {p} = {hw!r}  (not a usable range: the interval reaches zero)")
            continue
        lines.append(f"{p} = {hw!r}")
    return "\n".join(lines) + "\n"


def write_identification(res: IdentifyResult, out, *, prior_sources: dict | None = None) -> dict:
    """Write ``bell.toml``, ``uncertainty.toml`` and ``report.json`` into ``out``.

    Parameters
    ----------
    res : IdentifyResult
    out : str or path-like
        An existing directory.
    prior_sources : dict, optional
        Where the prior's values came from (:func:`bell_toml`).

    Returns
    -------
    dict
        ``{"bell": path, "uncertainty": path, "report": path}``.
    """
    out = Path(out)
    paths = {"bell": out / "bell.toml", "uncertainty": out / "uncertainty.toml",
             "report": out / "report.json"}
    write_atomic(paths["bell"], bell_toml(res, prior_sources))
    write_atomic(paths["uncertainty"], uncertainty_toml(res))
    write_json(paths["report"], res.to_dict())
    return paths
