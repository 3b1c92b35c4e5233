"""Writing results safely: atomic files and JSON of numpy-laden objects.

Every module that writes a result goes through these functions, so a run
that is killed never leaves a half-written file, files get the user's umask,
every number is written at the same stated precision (:data:`DIGITS`
significant digits; schedule times and amplitudes in full, shortest
round-trip) and every output states its units: a ``units`` table in each
JSON object, a sidecar ``NAME.units.json`` next to each table ``NAME.csv``
(:mod:`bellopt._units`). JSON treats non-finite numbers as ``null``.
"""
from __future__ import annotations

import dataclasses
import itertools
import json
import math
import os
from pathlib import Path

from ._units import units_of, units_of_columns

__all__ = ["json_safe", "write_atomic", "write_json", "write_csv", "write_parquet",
           "write_units_sidecar",
           "units_path", "save_figure", "figure_bytes", "figure_formats", "rounded", "DIGITS",
           "EXACT_KEYS"]

#: Significant digits of the numbers in every output table and JSON file.
DIGITS = 10
#: Keys and columns written with every digit (shortest round-trip): schedule
#: times and amplitudes, which a replay reads back and must reproduce exactly.
EXACT_KEYS = frozenset({"t_start", "t_end", "amplitude", "schedule", "rows"})


def json_safe(obj, *, keep_nan: bool = False):
    """A copy of ``obj`` that :func:`json.dumps` accepts with ``allow_nan=False``.

    Parameters
    ----------
    obj : object
        Nested dicts, lists, tuples, dataclasses, numpy scalars and arrays,
        numbers and strings.
    keep_nan : bool, optional
        Keep non-finite floats as they are (for internal caches that Python
        reads back, where NaN must stay NaN); default False.

    Returns
    -------
    object
        The same structure with dataclasses as dicts (without the fields marked
        ``omit_default`` that hold their default), numpy objects as Python
        ones, non-finite floats as ``None`` (unless ``keep_nan``) and
        anything else unknown as its ``str``.
    """
    def rec(v):
        return json_safe(v, keep_nan=keep_nan)


    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        # a field marked omit_default is written only where it differs from its default
        return {f.name: rec(getattr(obj, f.name)) for f in dataclasses.fields(obj)
                if not (f.metadata.get("omit_default") and getattr(obj, f.name) == f.default)}
    if isinstance(obj, dict):
        return {str(k): rec(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [rec(v) for v in obj]
    if hasattr(obj, "tolist") and not isinstance(obj, (str, bytes)):
        return rec(obj.tolist())
    if isinstance(obj, bool) or obj is None or isinstance(obj, (int, str)):
        return obj
    if isinstance(obj, float):
        return obj if keep_nan or math.isfinite(obj) else None
    if isinstance(obj, Path):
        return str(obj)
    try:
        v = float(obj)
    except (TypeError, ValueError):
        return str(obj)
    return v if keep_nan or math.isfinite(v) else None


#: Numbers the temporary files of one process (:func:`write_atomic`).
_TMP_COUNT = itertools.count()


def write_atomic(path: Path, data) -> None:
    """Write ``data`` to ``path`` through a temporary file and a rename.

    The file gets the mode a plain ``open(path, "w")`` would give it (0644
    under the usual umask 022), not the 0600 of a temporary file; on any
    failure (disk full, no permission) the temporary file is removed and the
    previous content of ``path``, if any, stays as it was.

    Parameters
    ----------
    path : pathlib.Path
        Destination; its directory must exist.
    data : str or bytes
        The whole content.
    """
    path = Path(path)
    # The temporary file's name is known before it exists, so an interrupt that lands
    # while it is being created (inside tempfile.mkstemp it could not be named) still
    # removes it; the process id and a counter keep it apart from any other writer's.
    tmp = path.with_name(f".{path.name}.{os.getpid()}-{next(_TMP_COUNT)}.tmp")
    try:
        # 0o666 less the umask, as open(path, "w") gives
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o666)
        with os.fdopen(fd, "wb" if isinstance(data, bytes) else "w") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        # name the file asked for, not the temporary one (a full disk names none)
        raise OSError(exc.errno, exc.strerror, str(path)) from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def rounded(obj, digits: int = DIGITS, *, exact=()):
    """``obj`` (from :func:`json_safe`) with every float at ``digits`` significant digits.

    Parameters
    ----------
    obj : object
        Nested dicts and lists of JSON values.
    digits : int, optional
        Significant digits; default :data:`DIGITS` (10).
    exact : collection of str, optional
        Keys whose values keep every digit (e.g. schedule rows, which a replay
        must read back exactly).

    Returns
    -------
    object
    """
    if isinstance(obj, dict):
        return {k: (v if k in exact else rounded(v, digits, exact=exact)) for k, v in obj.items()}
    if isinstance(obj, list):
        return [rounded(v, digits, exact=exact) for v in obj]
    if isinstance(obj, float) and math.isfinite(obj):
        return float(f"{obj:.{digits}g}")
    return obj


def write_json(path: Path, obj, *, indent: int | None = 2, sort_keys: bool = False,
               units: bool = True, exact=EXACT_KEYS, digits: int | None = DIGITS) -> None:
    """Write ``json_safe(obj)`` to ``path`` atomically (strict JSON, no NaN).

    Floats are written at :data:`DIGITS` significant digits (keys in
    ``exact`` keep all of theirs), and a dict gets a ``units`` table: the
    unit of every key in it that has one (:func:`bellopt._units.units_of`).

    Parameters
    ----------
    path : pathlib.Path
        Destination file.
    obj : object
        Anything :func:`json_safe` accepts.
    indent : int or None, optional
        Indentation of :func:`json.dumps`; default 2.
    sort_keys : bool, optional
        Sort the keys of every object; default False.
    units : bool, optional
        Add the ``units`` table (default True).
    exact : collection of str, optional
        Keys written with every digit; default :data:`EXACT_KEYS`.
    digits : int or None, optional
        Significant digits (None: every digit, for files read back as inputs).
    """
    data = json_safe(obj)
    if digits is not None:
        data = rounded(data, digits, exact=exact)
    if units and isinstance(data, dict):
        data = dict(data)
        data["units"] = units_of(data)
    write_atomic(path, json.dumps(data, indent=indent, sort_keys=sort_keys,
                                  allow_nan=False) + "\n")


def write_csv(path: Path, frame, *, exact=EXACT_KEYS, units: bool = True,
              unit_of: dict | None = None) -> None:
    """Write a table as CSV atomically, floats at :data:`DIGITS` significant digits,
    with its units in the sidecar ``NAME.units.json``.

    Parameters
    ----------
    path : pathlib.Path
        Destination, ``NAME.csv``.
    frame : pandas.DataFrame or list of dict
        The rows.
    exact : collection of str, optional
        Columns written with every digit (shortest round-trip); default :data:`EXACT_KEYS`.
    units : bool, optional
        Write the sidecar (default True).
    unit_of : dict, optional
        Units of columns whose name does not tell it (e.g. a continuation parameter).
    """
    import pandas as pd

    path = Path(path)
    df = frame if isinstance(frame, pd.DataFrame) else pd.DataFrame(list(frame))
    out = df.copy()
    for c in out.columns:
        if c not in exact and out[c].dtype.kind == "f":
            # NaN as an empty field, as pandas writes it
            out[c] = ["" if v != v else f"{v:.{DIGITS}g}" for v in out[c].tolist()]
    write_atomic(path, out.to_csv(index=False))
    if units:
        write_units_sidecar(path, list(df.columns), unit_of=unit_of)


def write_parquet(path: Path, frame) -> None:
    """Write a table as Parquet (needs pyarrow), atomically.

    pyarrow writing to the file itself left a part-written file where the disk filled, and
    its error named no file: the table goes to memory first, then through
    :func:`write_atomic`.

    Parameters
    ----------
    path : pathlib.Path
        Destination, ``NAME.parquet``.
    frame : pandas.DataFrame
    """
    import io

    buf = io.BytesIO()
    frame.to_parquet(buf, index=False)
    write_atomic(Path(path), buf.getvalue())


def write_units_sidecar(path: Path, columns, *, unit_of: dict | None = None) -> None:
    """Write ``NAME.units.json`` next to the table ``NAME.csv``: the unit of each column.

    Parameters
    ----------
    path : pathlib.Path
        The table.
    columns : list of str
    unit_of : dict, optional
        Units of columns whose name does not tell it.
    """
    path = Path(path)
    units = {**units_of_columns(columns), **(unit_of or {})}
    write_atomic(units_path(path), json.dumps({"file": path.name, "units": units},
                                              indent=1) + "\n")


def units_path(path: Path) -> Path:
    """The units sidecar of a table: ``NAME.csv`` -> ``NAME.units.json``."""
    path = Path(path)
    return path.with_name(path.stem + ".units.json")


def figure_formats() -> set:
    """The file suffixes :func:`save_figure` can write (``png``, ``pdf``, ``svg``, ...).

    Selects matplotlib's non-interactive Agg backend first (no display is needed).

    Returns
    -------
    set of str
    """
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    return set(FigureCanvasAgg.get_supported_filetypes())


def figure_bytes(fig, fmt: str = "png", **kwargs) -> bytes:
    """A matplotlib figure rendered in memory (to be written later, e.g. with a group of files).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    fmt : str, optional
        File format; default ``"png"``.
    **kwargs
        Passed to ``fig.savefig`` (e.g. ``dpi``).

    Returns
    -------
    bytes
    """
    import io

    import matplotlib

    matplotlib.use("Agg")  # no display is needed, on any machine
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, **kwargs)
    return buf.getvalue()


def save_figure(fig, path: Path, **kwargs) -> None:
    """Render a matplotlib figure in memory, then write it atomically (format from the suffix).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : pathlib.Path
    **kwargs
        Passed to ``fig.savefig`` (e.g. ``dpi``).
    """
    path = Path(path)
    write_atomic(path, figure_bytes(fig, path.suffix.lstrip(".").lower() or "png", **kwargs))
