"""Build ``report.html`` from a ``bellopt solve`` output folder (see :mod:`bellopt.report`)."""
from __future__ import annotations

import base64
import html
import json
import math
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path

from .._io import write_atomic
from .._units import unit
from ..params import ParameterError

__all__ = ["ReportError", "ReportResult", "fmt", "write_report", "LOADS_COLUMNS"]

#: Design-table columns the loads on the belfry give (shown when present).
LOADS_COLUMNS = ("peak_horizontal_kN", "peak_vertical_kN", "horizontal_factor",
                 "vertical_factor", "peak_moment_kNm", "tower_check", "tower_frequency_Hz",
                 "tower_margin")



class ReportError(ParameterError):
    """A folder the report cannot be made from (a user error: says which command makes it)."""


@dataclass(frozen=True)
class ReportResult:
    """What :func:`write_report` returns.

    Attributes
    ----------
    status : str
        ``"ok"``.
    message : str
    path : Path
        The page written.
    interactive : bool
        Whether Plotly figures are in it (else static PNGs only).
    wall_time : float
        s.
    """

    status: str
    message: str
    path: Path
    interactive: bool
    wall_time: float

    def to_dict(self) -> dict:
        """The fields, the path as a string.

        Returns
        -------
        dict
        """
        return {"status": self.status, "message": self.message, "path": str(self.path),
                "interactive": self.interactive, "wall_time": self.wall_time}


def fmt(v) -> str:
    """How the report prints a value from a result file (the one number formatter).

    Parameters
    ----------
    v : object
        None, bool, int, float (inf: a missed target) or str.

    Returns
    -------
    str
        ``-`` for None/NaN/empty, ``missed`` for inf, ``yes``/``no``, integers as they
        are, other floats with 4 significant digits.
    """
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "-"
        if math.isinf(v):
            return "missed"
        if v == int(v) and abs(v) < 1e6:
            return str(int(v))
        return f"{v:.4g}"
    try:
        import numpy as np

        if isinstance(v, np.generic):
            return fmt(v.item())
    except ImportError:  # pragma: no cover
        pass
    s = str(v)
    if s.lower() in ("nan", ""):
        return "-"
    if s in ("True", "False"):
        return "yes" if s == "True" else "no"
    return s


def _e(v) -> str:
    return html.escape(fmt(v))


def _table(rows, cols, heads=None, cls="") -> str:
    heads = heads or cols
    out = [f'<table class="{cls}"><thead><tr>'
           + "".join(f"<th>{html.escape(h)}</th>" for h in heads) + "</tr></thead><tbody>"]
    for r in rows:
        out.append("<tr>" + "".join(f"<td>{_e(r.get(c))}</td>" for c in cols) + "</tr>")
    out.append("</tbody></table>")
    return "".join(out)


def _img(path: Path, alt: str) -> str:
    if not path.is_file():
        return ""
    data = base64.b64encode(path.read_bytes()).decode()
    return (f'<figure><img alt="{html.escape(alt)}" src="data:image/png;base64,{data}">'
            f"<figcaption>{html.escape(alt)}</figcaption></figure>")


def _records(frame):
    return [{k: (None if _isnan(v) else v) for k, v in r.items()}
            for r in frame.to_dict("records")]


def _isnan(v) -> bool:
    return isinstance(v, float) and math.isnan(v)


class _Figs:
    """Plotly figures as HTML snippets; the first carries Plotly's JavaScript inline."""

    def __init__(self, enabled: bool | None):
        self.go = self.pio = None
        if enabled is not False:
            try:
                import plotly.graph_objects as go
                import plotly.io as pio
            except ImportError:
                if enabled:
                    raise ReportError("interactive figures need plotly: pip install "
                                      "'bellopt[report]'") from None
            else:
                self.go, self.pio = go, pio
        self.first = True

    @property
    def on(self) -> bool:
        return self.go is not None

    def html(self, fig) -> str:
        fig.update_layout(template="plotly_white", margin=dict(l=60, r=20, t=40, b=50),
                          height=420)
        snippet = self.pio.to_html(fig, full_html=False, include_plotlyjs=self.first,
                                   config={"displaylogo": False, "responsive": True})
        self.first = False
        return f'<div class="plot">{snippet}</div>'


def _load(folder: Path):
    import pandas as pd

    summary_path = folder / "summary.json"
    if not folder.is_dir():
        raise ReportError(f"{folder}: no such folder; make one with 'bellopt solve "
                          "PROBLEM.toml' (it writes results/NAME/)")
    if not summary_path.is_file() or not (folder / "design_table.csv").is_file():
        raise ReportError(f"{folder}: no design results (summary.json, design_table.csv); "
                          "make them with 'bellopt solve PROBLEM.toml --results "
                          f"{folder.parent}'")
    try:
        summary = json.loads(summary_path.read_text())
        table = pd.read_csv(folder / "design_table.csv")
    except (OSError, ValueError) as exc:
        raise ReportError(f"{folder}: cannot read the results ({exc}); re-run 'bellopt solve'") \
            from None
    if len(table.columns) and "lr" not in table.columns:  # e.g. the columns l_r, T
        raise ReportError(f"{folder}: design_table.csv has no lr column (an older bellopt "
                          "wrote it); re-run 'bellopt solve PROBLEM.toml' (it reuses its "
                          "cache.json) and then the report")
    return summary, table


def _section(title: str, body: str, sid: str) -> str:
    return f'<section id="{sid}"><h2>{html.escape(title)}</h2>{body}</section>'


def _p(text: str) -> str:
    return f"<p>{html.escape(text)}</p>"


def _launch_entry(summary: dict, best: dict):
    for e in summary.get("launches") or []:
        if math.isclose(e["lr"], best["lr"]) and math.isclose(e["torque"], best["torque"]):
            return e
    return None


@dataclass(frozen=True)
class _Page:
    """What every section of the page reads: the folder, its summary and design table, the
    figure maker, and the recommended design's row (None when no design was judged)."""

    folder: Path
    summary: dict
    table: object  # pandas.DataFrame
    figs: _Figs
    best: dict | None


def write_report(folder, *, out=None, interactive: bool | None = None) -> ReportResult:
    """Write ``folder/report.html`` from what ``bellopt solve`` left in ``folder``.

    Parameters
    ----------
    folder : str or path-like
        A problem's output folder (``results/NAME``).
    out : str or path-like, optional
        The page to write (default ``folder/report.html``).
    interactive : bool, optional
        Plotly figures: None (default) when plotly is installed, True to require it,
        False for static PNGs only.

    Returns
    -------
    ReportResult

    Raises
    ------
    ReportError
        For a folder without results (the message says which command makes them), or
        ``interactive=True`` without plotly.
    """
    t0 = time.perf_counter()
    folder = Path(folder)
    summary, table = _load(folder)
    figs = _Figs(interactive)
    best = _records(table.head(1))[0] if len(table) else None
    pg = _Page(folder, summary, table, figs, best)
    parts = [_section("The problem and the bell", _problem_section(pg), "problem")]
    if best is None:
        parts.append(_section("The recommended design", _p(summary.get("message", "")),
                              "design"))
    else:
        entry = _launch_entry(summary, best)
        parts += [_section("The recommended design", _design_section(pg), "design"),
                  _section("The scheme and its margins", _scheme_section(pg), "scheme"),
                  _section("The launch", _launch_section(pg, entry), "launch"),
                  _section("Robustness", _robustness_section(pg, entry), "robustness"),
                  _section("Loads on the belfry", _loads_section(pg), "loads")]
    parts.append(_section("Assumptions", _assumptions_section(pg), "assumptions"))
    page = _page(summary, parts)
    path = Path(out) if out is not None else folder / "report.html"
    write_atomic(path, page)
    dt = time.perf_counter() - t0
    return ReportResult("ok", f"wrote {path} ({'interactive' if figs.on else 'static'})",
                        path, figs.on, dt)


def _page(summary: dict, parts) -> str:
    """The whole page around its sections."""
    title = f"bellopt report: {summary.get('problem')}"
    desc = summary.get("description") or ""
    page = (f"<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>"
            f"<h1>{html.escape(title)}</h1>"
            + (_p(desc) if desc else "") + _p(f"{summary.get('status')}: "
                                                f"{summary.get('message')}")
            + "<nav>" + " ".join(f'<a href="#{i}">{html.escape(t)}</a>' for i, t in (
                ("problem", "problem"), ("design", "design"), ("scheme", "scheme"),
                ("launch", "launch"), ("robustness", "robustness"), ("loads", "loads"),
                ("assumptions", "assumptions"))) + "</nav>"
            + "".join(parts) + "</body></html>")
    return page


def _problem_section(pg: _Page) -> str:
    """The problem, the bell with its provenance, the uncertainty set."""
    summary = pg.summary
    st = summary.get("settings", {})
    prov = summary.get("provenance", {})
    rows = [{"k": "problem", "v": summary.get("problem")},
            {"k": "wanted scheme(s)", "v": ", ".join(summary.get("schemes", []))},
            {"k": "objective", "v": summary.get("objective")},
            {"k": "drive sensor", "v": summary.get("sensor", "none")},
            {"k": "l_r range, m", "v": " .. ".join(fmt(x) for x in st.get("lr", []))},
            {"k": "T range, N m", "v": " .. ".join(fmt(x) for x in st.get("torque", []))},
            {"k": "candidates compared in full", "v": st.get("candidates")},
            {"k": "settled judgement at, s", "v": st.get("settled_at")},
            {"k": "perceived judgement at, s", "v": st.get("perceived_at")},
            {"k": "problem file", "v": prov.get("problem_file")},
            {"k": "bellopt / casadi / ipopt", "v": " / ".join(
                str(prov.get(k)) for k in ("bellopt", "casadi", "ipopt"))}]
    body = _table(rows, ["k", "v"], ["", ""], "kv")
    bell = summary.get("bell") or {}
    if bell:
        body += "<h3>The bell</h3>" + _bell_table(bell, summary.get("bell_sources") or {},
                                                  summary.get("bell_deg") or {})
    body += _p(_bell_origin(prov.get("problem_source") or ""))
    unc = summary.get("uncertainty") or {}
    if unc.get("ranges"):
        body += "<h3>Uncertainty</h3>" + _p(
            "Every launch is replayed on plants sampled from this set (half-widths: relative "
            "for the bell's parameters and the delivered torque torque_gain, absolute m for "
            "l_r).")
        body += _table([{"k": k, "v": v} for k, v in unc["ranges"].items()] +
                       [{"k": "plants", "v": unc.get("plants")},
                        {"k": "seed", "v": unc.get("seed")}], ["k", "v"], ["", "+-"])
    return body


def _bell_origin(source: str) -> str:
    """One sentence on where the bell came from, read from the problem file's text."""
    try:
        table = tomllib.loads(source).get("bell", {})
    except tomllib.TOMLDecodeError:
        table = {}
    if not isinstance(table, dict) or not table:
        return "The bell is the reference bell of the model documentation."
    if "file" in table:
        extra = ", with the problem file's own values for " + ", ".join(
            k for k in table if k != "file") if len(table) > 1 else ""
        return f"The bell is read from the bell file {table['file']} (its path relative to the " \
               f"problem file){extra}."
    return "The bell is given in the problem file's [bell] table."


def _bell_table(bell: dict, sources: dict, degrees: dict) -> str:
    """The bell's parameters with their units (angles in degrees too, where the results
    give them) and where each came from (computed, assumed, fitted, given, borrowed)."""
    rows = []
    for k, v in bell.items():
        u = unit(k) or ""
        shown = f"{fmt(v)} ({fmt(degrees[k])}°)" if k in degrees else v
        rows.append({"p": k, "v": shown, "u": u.replace("^2", "²"), "s": sources.get(k, "")})
    if not sources:  # results written before the sources were kept
        return _table(rows, ["p", "v", "u"], ["parameter", "value", "unit"])
    return _table(rows, ["p", "v", "u", "s"], ["parameter", "value", "unit", "source"])


def _design_section(pg: _Page) -> str:
    """The recommended design, why, the rules and the candidates compared in full."""
    summary, table, best, folder = pg.summary, pg.table, pg.best, pg.folder
    rk = summary.get("design_ranking") or {}
    rows = [{"k": k, "v": best.get(c)} for k, c in (
        ("l_r, m", "lr"), ("T, N m", "torque"), ("scheme", "scheme"),
        ("recommended launch", "recommended_launch"),
        ("its worst transient over the plants, s", "transient_worst"),
        ("its p95 transient, s", "transient_p95"),
        ("on target at the perceived judgement, share", "on_target_2min_share"),
        ("peak motor torque, N m", "peak_motor_torque"),
        ("design score", "design_score"), ("on the Pareto front", "pareto"))]
    body = _table(rows, ["k", "v"], ["", ""], "kv")
    body += _p("Why this design: " + (rk.get("message") or "the first candidate of the "
                                       "objective's order"))
    body += _p("Why this launch: " + fmt(best.get("recommended_why")))
    body += "<h3>The rules</h3>" + _p(summary.get("design_rule", "")) + _p(
        summary.get("launch_rule", ""))
    if rk.get("limits") or rk.get("weights"):
        body += _table([{"k": k, "v": v} for k, v in {**rk.get("limits", {}),
                                                         **rk.get("weights", {})}.items()],
                       ["k", "v"], ["limit / weight", "value"])
    judged = table[table["transient_worst"].notna()] if "transient_worst" in table else \
        table.iloc[0:0]
    cols = [c for c in ("lr", "torque", "scheme", "recommended_launch", "transient_worst",
                        "stability_margin_torque", "stability_margin_lr", "basin_stability",
                        "peak_motor_torque", *[c for c in LOADS_COLUMNS if c in table],
                        "meets_limits", "pareto", "design_score") if c in table]
    judged = judged.copy()
    for col in ("recommended_design", "pareto"):  # results older than the ranking
        if col not in judged:
            judged[col] = False
    if len(judged):
        body += _candidates(pg, judged, cols)
    body += _img(folder / "pareto_front.png", "Pareto front (static)")
    return body


def _candidates(pg: _Page, judged, cols) -> str:
    """The candidates compared in full: their table, and a figure to hover over."""
    body = "<h3>The candidates compared in full</h3>" + _table(_records(judged[cols]), cols)
    if not pg.figs.on:
        return body
    go = pg.figs.go
    hover = ["<br>".join(f"{c}: {fmt(r.get(c))}" for c in cols) for r in _records(judged[cols])]
    y = [v if math.isfinite(v) else None for v in judged["transient_worst"]]
    fig = go.Figure(go.Scatter(
        x=judged["stability_margin_torque"], y=y, mode="markers",
        marker=dict(size=14, color=judged["basin_stability"], colorscale="Viridis",
                    cmin=0, cmax=1, colorbar=dict(title="basin"),
                    symbol=["star" if r else ("circle" if p else "circle-open")
                            for r, p in zip(judged["recommended_design"], judged["pareto"])],
                    line=dict(width=1, color="black")),
        hovertext=hover, hoverinfo="text"))
    fig.update_layout(title="Candidates: hover for a design's figures",
                      xaxis_title="stability margin in T, N m",
                      yaxis_title="recommended launch: worst transient, s")
    return body + pg.figs.html(fig)


def _scheme_section(pg: _Page) -> str:
    """The recommended design's scheme, its margins and the diagrams."""
    import pandas as pd

    figs, best, folder = pg.figs, pg.best, pg.folder
    rows = [{"k": k, "v": best.get(c)} for k, c in (
        ("scheme (settled)", "scheme"), ("scheme at the perceived judgement", "scheme_2min"),
        ("stability margin in T, N m", "stability_margin_torque"),
        ("stability margin in l_r, m", "stability_margin_lr"),
        ("stability margin only a lower bound", "stability_margin_is_lower_bound"),
        ("basin stability", "basin_stability"),
        ("coexisting stable schemes", "coexisting_schemes"),
        ("grid margin in l_r, m", "robustness_margin_lr"),
        ("grid margin in T, N m", "robustness_margin_torque"),
        ("largest energy dissipated at one impact, J", "max_energy_dissipated"))]
    body = _table(rows, ["k", "v"], ["", ""], "kv")
    cells = folder / "diagram_cells.csv"
    if figs.on and cells.is_file():
        c = pd.read_csv(cells)
        schemes = sorted(c["scheme"].astype(str).unique())
        code = {s: i for i, s in enumerate(schemes)}
        lrs = sorted(c["lr"].unique())
        Ts = sorted(c["torque"].unique())
        z = [[None] * len(lrs) for _ in Ts]
        text = [[""] * len(lrs) for _ in Ts]
        for r in c.to_dict("records"):
            i, j = Ts.index(r["torque"]), lrs.index(r["lr"])
            z[i][j] = code[str(r["scheme"])]
            text[i][j] = (f"l_r {fmt(r['lr'])} m, T {fmt(r['torque'])} N m<br>settled: "
                          f"{r['scheme']}, transient {fmt(r['transient_time'])} s<br>"
                          f"perceived: {r.get('scheme_2min')}")
        n = max(len(schemes) - 1, 1)
        fig = figs.go.Figure(figs.go.Heatmap(
            x=lrs, y=Ts, z=z, text=text, hoverinfo="text", zmin=-0.5, zmax=n + 0.5,
            colorscale="Turbo", colorbar=dict(tickvals=list(range(len(schemes))),
                                              ticktext=schemes)))
        fig.add_trace(figs.go.Scatter(x=[best["lr"]], y=[best["torque"]], mode="markers",
                                      marker=dict(symbol="star", size=16, color="white",
                                                  line=dict(color="black", width=1)),
                                      hovertext=["recommended design"], hoverinfo="text"))
        fig.update_layout(title="Settled scheme: hover on a cell", xaxis_title="l_r, m",
                          yaxis_title="T, N m", showlegend=False)
        body += figs.html(fig)
    body += _img(folder / "diagram_settled.png", "settled diagram")
    body += _img(folder / "diagram_perceived.png", "perceived diagram")
    return body


def _launch_section(pg: _Page, entry) -> str:
    """Every launch kind's figures for the recommended design and the recommended one push by push."""
    if entry is None:
        return _p("The launches of this design were not compared (outputs.optimise_launch "
                  "or not among the best candidates): recommended by its nominal "
                  "transient only.")
    body = _table(_launch_rows(entry), ["launch", "rank", "nominal", "median", "p95", "worst",
                                        "worst_target_exists", "missed", "peak", "energy"],
                  ["launch", "rank for this drive", "nominal, s", "median, s",
                   "p95, s", "worst, s", "worst where the target orbit exists, s",
                   "plants missed", "peak amplitude, N m", "motor energy, J"])
    for k, v in (entry.get("extra_launches") or {}).items():
        body += _p(f"{k}: {v}")
    body += _pushes_section(pg, entry)
    if entry.get("figure"):
        body += _img(pg.folder / entry["figure"], "launches on the nominal bell")
    return body


def _launch_rows(entry) -> list:
    """One row per launch kind: its nominal transient, its spread over the plants, its rank."""
    rob = entry.get("robustness") or {}
    ranking = (entry.get("recommendation") or {}).get("ranking", [])
    rows = []
    for r in entry.get("launches", []):
        s = dict(rob.get(r["launch"], {}))
        if s.get("n_missed"):  # JSON writes a missed plant's inf as null
            for k in ("median", "p95", "worst", "worst_target_exists"):
                if s.get(k) is None and k in s:
                    s[k] = math.inf
        rows.append({"launch": r["launch"], "nominal": r.get("transient_time"),
                     "median": s.get("median"), "p95": s.get("p95"),
                     "worst": s.get("worst"),
                     "worst_target_exists": s.get("worst_target_exists"),
                     "missed": s.get("n_missed"), "peak": r.get("peak_torque"),
                     "energy": r.get("motor_energy"),
                     "rank": next((x["rank"] for x in ranking if x["launch"] == r["launch"]),
                                  None)})
    return rows


def _pushes_section(pg: _Page, entry) -> str:
    """The recommended launch push by push (a table, and its amplitudes as a figure)."""
    import pandas as pd

    rec = pg.best.get("recommended_launch")
    pf = pg.folder / entry["pushes_file"] if entry.get("pushes_file") else None
    if pf is None or not pf.is_file():
        return ""
    p = pd.read_csv(pf)
    p = p[p["launch"] == rec]
    body = f"<h3>The recommended launch ({html.escape(str(rec))}), push by push</h3>"
    if not len(p):
        return body + _p("This launch is not a time table (the constant drive, or a "
                         "feedback law that decides each push on the bell): no pushes "
                         "to list.")
    body += _p("On the nominal bell; after the last push the drive runs at T.")
    body += _push_table(_records(p))
    if pg.figs.on:
        xs, ys = [], []
        for r in _records(p):
            xs += [r["t_start"], r["t_end"], None]
            ys += [r["amplitude_start"], r["amplitude_end"], None]
        fig = pg.figs.go.Figure(pg.figs.go.Scatter(x=xs, y=ys, mode="lines+markers"))
        fig.update_layout(title="Motor amplitude per push", xaxis_title="t, s",
                          yaxis_title="amplitude, N m")
        body += pg.figs.html(fig)
    return body


def _robustness_section(pg: _Page, entry) -> str:
    """The transients over the sampled plants."""
    import pandas as pd

    figs, folder = pg.figs, pg.folder
    body = ""
    if entry is not None:
        pl = folder / entry["plants_file"] if entry.get("plants_file") else None
        if figs.on and pl is not None and pl.is_file():
            d = pd.read_csv(pl)
            d = d[d["in_set"].astype(str) == "True"]
            fig = figs.go.Figure()
            for name, g in d.groupby("launch", sort=False):
                ok = g[g["status"] == "ok"]
                fig.add_trace(figs.go.Box(
                    y=ok["transient_time"], name=str(name), boxpoints="all", jitter=0.4,
                    pointpos=0, hovertext=[f"plant {p}: {fmt(t)} s" for p, t in
                                           zip(ok["plant"], ok["transient_time"])],
                    hoverinfo="text"))
            fig.update_layout(title="Transient on each plant that reaches the target "
                                    "(hover: the plant)", yaxis_title="transient, s",
                              yaxis_type="log", showlegend=False)
            body += figs.html(fig)
        if entry.get("robustness_figure"):
            body += _img(folder / entry["robustness_figure"], "robustness over the plants")
    if not body:
        body = _p("Not computed for this design.")
    return body


def _loads_section(pg: _Page) -> str:
    """The recommended design's loads on the belfry, where computed."""
    table, best = pg.table, pg.best
    loads = [c for c in LOADS_COLUMNS if c in table and best.get(c) is not None]
    if loads:
        body = _table([{"k": c, "v": best.get(c)} for c in loads], ["k", "v"],
                      ["", ""], "kv")
    else:
        body = _p("Not computed: this version of the results has no loads columns.")
    return body


def _assumptions_section(pg: _Page) -> str:
    """What the figures assume."""
    st = pg.summary.get("settings", {})
    body = "<ul>" + "".join(f"<li>{html.escape(x)}</li>" for x in (
        f"The scheme is judged on a run from rest of {fmt(st.get('settled_at'))} s (settled) "
        f"and at {fmt(st.get('perceived_at'))} s (perceived).",
        "Transient times are those of the classifier: until the motion is periodic in the "
        "target scheme; a plant that never gets there counts as missed.",
        "Robustness figures replay each launch on the sampled plants of the uncertainty set "
        "above; plants on which the target has no stable orbit are named and left out of "
        "the worst case the launch rule uses.",
        "Stability margins come from continuing the scheme's periodic orbit in T and l_r; "
        "basin stability is the share of sampled disturbances from which the bell returns.",
        "The motor pushes only inside its zone near the bottom of the swing; amplitudes are "
        "bounded by the problem's [motor] settings.",
        "Nothing here is a structural approval: the loads section, where present, is the "
        "model's estimate.")) + "</ul>"
    return body


def _push_table(rows) -> str:
    out = ['<table class="pushes"><thead><tr><th>push</th><th>from, s</th><th>to, s</th>'
           "<th>amplitude at the start, N m</th><th>amplitude at the end, N m</th></tr>"
           "</thead><tbody>"]
    for r in rows:
        out.append(f'<tr><td data-derived="push">{_e(r["push"])}</td><td>{_e(r["t_start"])}'
                   f'</td><td>{_e(r["t_end"])}</td><td>{_e(r["amplitude_start"])}</td>'
                   f'<td>{_e(r["amplitude_end"])}</td></tr>')
    out.append("</tbody></table>")
    return "".join(out)


_CSS = """
body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;
color:#222;line-height:1.4}
h1{font-size:1.6em}h2{border-bottom:2px solid #ccd;padding-bottom:.2em;margin-top:2em}
table{border-collapse:collapse;margin:.6em 0;font-size:.9em}
th,td{border:1px solid #ccd;padding:.25em .5em;text-align:left}
th{background:#eef}table.kv td:first-child{color:#555}
figure{margin:1em 0}figure img{max-width:100%}figcaption{color:#555;font-size:.85em}
nav a{margin-right:1em}.plot{margin:1em 0}
"""
