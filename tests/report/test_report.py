"""bellopt report: a self-contained page whose every number comes from the result files,
loaded by a real browser (headless Chromium) without console errors."""
import json
import re
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import pandas as pd
import pytest

from bellopt.cli import main
from bellopt.design.problem import load_problem
from bellopt.design.solver import solve
from bellopt.report import ReportError, fmt, write_report

ROOT = Path(__file__).resolve().parents[2]
SMALL = """
name = "small_report"
description = "report test"
[design]
lr = [0.0, 0.02]
lr_step = 0.02
torque = [225.0, 250.0]
torque_step = 25.0
[target]
schemes = ["falling_2"]
[outputs]
optimise_launch = false
settled_at = 900.0
"""
NUM = re.compile(r"(?<![\w.])-?\d+(?:\.\d+)?(?:e[+-]?\d+)?(?![\w.])")


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    d = tmp_path_factory.mktemp("report")
    (d / "p.toml").write_text(SMALL)
    res = solve(load_problem(d / "p.toml"), results_dir=d, workers=1, progress=False)
    return res.out_dir


class _Text(HTMLParser):
    """The page's visible text (outside script and style) and the derived push numbers."""

    def __init__(self):
        super().__init__()
        self.skip = 0
        self.text = []
        self.derived = []
        self._in_derived = False

    def handle_starttag(self, tag, attrs):
        if tag in ("script", "style"):
            self.skip += 1
        self._in_derived = tag == "td" and ("data-derived", "push") in attrs

    def handle_endtag(self, tag):
        if tag in ("script", "style"):
            self.skip -= 1
        self._in_derived = False

    def handle_data(self, data):
        if self.skip:
            return
        if self._in_derived:
            self.derived.append(data)
        else:
            self.text.append(data)


def _file_numbers(folder: Path) -> set:
    """Every value of the result files, as the report formats it, and every number written
    inside their strings."""
    allowed = set()

    def add(v):
        allowed.add(fmt(v))
        if isinstance(v, str):
            allowed.update(NUM.findall(v))

    def walk(x):
        if isinstance(x, dict):
            for k, v in x.items():
                add(k)
                walk(v)
        elif isinstance(x, list):
            for v in x:
                walk(v)
        else:
            add(x)

    walk(json.loads((folder / "summary.json").read_text()))
    for csv in [*folder.glob("*.csv"), *folder.glob("launches/*.csv")]:
        for v in pd.read_csv(csv).to_numpy().ravel():
            add(v.item() if hasattr(v, "item") else v)
    return allowed


def _check_numbers(page: Path, folder: Path):
    p = _Text()
    p.feed(page.read_text())
    allowed = _file_numbers(folder)
    shown = NUM.findall(" ".join(p.text))
    assert shown, "the page shows no numbers"
    foreign = sorted(set(shown) - allowed)
    assert not foreign, f"numbers on the page that are in no result file: {foreign[:20]}"
    # push numbers count the rows of the pushes table: 1, 2, ..., n
    pushes = [int(x) for x in p.derived]
    if pushes:
        assert pushes == list(range(1, len(pushes) + 1))
    return shown


#: A solved reference problem (bellopt solve problems/reference.toml on a loaded machine:
#: the optimiser ran out of time, the other launches were replayed on the 64 plants);
#: figures left out.
SOLVED = Path(__file__).parent / "data" / "reference_solved"


def test_report_of_a_solved_problem_with_launches(tmp_path):
    page = write_report(SOLVED, out=tmp_path / "ref.html", interactive=False).path
    shown = _check_numbers(page, SOLVED)
    text = page.read_text()
    s = json.loads((SOLVED / "summary.json").read_text())
    best = s["best"]
    assert best["recommended_launch"] == "energy_pumping"
    assert "push by push" in text and 'data-derived="push"' in text
    assert fmt(best["transient_worst"]) in shown
    pushes = pd.read_csv(SOLVED / "launches" / "lr+0.000_T229.6_pushes.csv")
    for v in pushes.loc[pushes["launch"] == "energy_pumping", "amplitude_start"]:
        assert fmt(float(v)) in shown
    assert "missed" in text  # constant and quadratic miss 6 plants


def _shipped():
    for s in sorted((ROOT / "results").glob("*/summary.json")):
        if "launch_rule" in json.loads(s.read_text()):
            yield s.parent


def test_every_number_comes_from_the_result_files(small, tmp_path):
    page = write_report(small, out=tmp_path / "small.html", interactive=False).path
    shown = _check_numbers(page, small)
    s = json.loads((small / "summary.json").read_text())
    assert fmt(s["best"]["torque"]) in shown and fmt(s["best"]["lr"]) in shown
    for folder in _shipped():  # with launches, pushes and robustness
        _check_numbers(write_report(folder, out=tmp_path / f"{folder.name}.html").path, folder)


def test_the_bell_table_gives_angles_in_degrees_and_each_parameters_source(small, tmp_path):
    page = write_report(small, out=tmp_path / "b.html", interactive=False).path.read_text()
    s = json.loads((small / "summary.json").read_text())
    alpha = f"<td>{fmt(s['bell']['alpha'])} ({fmt(s['bell_deg']['alpha'])}°)</td>"
    assert alpha in page and fmt(s["bell_deg"]["alpha"]) == "30.65"  # the reference: 0.5349 rad
    assert "<th>source</th>" in page and "<td>the reference bell</td>" in page
    assert "The bell is the reference bell of the model documentation." in page
    # results written before the sources were kept: the table without that column
    old = json.loads((small / "summary.json").read_text())
    old.pop("bell_sources"), old.pop("bell_deg")
    folder = tmp_path / "old"
    shutil.copytree(small, folder)
    (folder / "summary.json").write_text(json.dumps(old))
    page = write_report(folder, out=tmp_path / "o.html", interactive=False).path.read_text()
    assert "<th>source</th>" not in page and f"<td>{fmt(s['bell']['alpha'])}</td>" in page


def test_a_number_not_in_the_files_is_caught(small, tmp_path):
    page = write_report(small, out=tmp_path / "x.html", interactive=False).path
    page.write_text(page.read_text().replace("</h1>", "</h1><p>12345.678 N m</p>"))
    with pytest.raises(AssertionError, match="12345.678"):
        _check_numbers(page, small)


def test_static_page_is_self_contained(small, tmp_path):
    page = write_report(small, out=tmp_path / "s.html", interactive=False).path.read_text()
    assert "<script" not in page and "data:image/png;base64," in page
    assert not re.search(r"(src|href)=\"(https?:)?//", page)  # no network
    for section in ("The problem and the bell", "The recommended design", "The launch",
                    "Robustness", "Loads on the belfry", "Assumptions"):
        assert section in page
    assert "Not computed" in page  # no loads columns in this table


def test_loads_section_renders_when_the_table_has_loads(small, tmp_path):
    d = tmp_path / "withloads"
    shutil.copytree(small, d)
    t = pd.read_csv(d / "design_table.csv")
    t["peak_horizontal_kN"] = 12.5 + t.index
    t["horizontal_factor"] = 0.75
    t.to_csv(d / "design_table.csv", index=False)
    page = write_report(d, interactive=False).path.read_text()
    i = page.index("Loads on the belfry")
    assert "peak_horizontal_kN" in page[i:] and "12.5" in page[i:] and "0.75" in page[i:]


def test_folder_without_results_names_the_command(tmp_path, capsys):
    with pytest.raises(ReportError, match="bellopt solve"):
        write_report(tmp_path)
    assert main(["report", str(tmp_path / "missing")]) == 2
    assert "bellopt solve" in capsys.readouterr().err


def test_a_table_without_the_lr_column_asks_for_a_re_run(tmp_path, capsys):
    folder = tmp_path / "old"
    shutil.copytree(SOLVED, folder)
    t = folder / "design_table.csv"
    head, rest = t.read_text().split("\n", 1)
    t.write_text(head.replace("lr,torque,", "l_r,T,", 1) + "\n" + rest)
    with pytest.raises(ReportError, match="no lr column.*re-run 'bellopt solve"):
        write_report(folder)
    assert main(["report", str(folder)]) == 2
    assert "re-run 'bellopt solve" in capsys.readouterr().err


CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--enable-logging=stderr", "--v=0", "--virtual-time-budget=5000"]


def _chromium(tmp_path, url, *extra):
    r = subprocess.run([CHROMIUM, *FLAGS, f"--user-data-dir={tmp_path / 'profile'}", *extra,
                        url], capture_output=True, text=True, timeout=180)
    console = [ln for ln in r.stderr.splitlines() if ":CONSOLE" in ln]
    return r, console


@pytest.mark.skipif(CHROMIUM is None, reason="needs Chromium (.ci/run installs it)")
def test_real_browser_loads_the_page(small, tmp_path):
    pytest.importorskip("plotly")
    page = write_report(small, out=tmp_path / "b.html", interactive=True).path
    # the check itself: a page with a script error is caught
    bad = tmp_path / "bad.html"
    bad.write_text("<html><body><script>undefinedFunction();</script></body></html>")
    _, console = _chromium(tmp_path, bad.as_uri(), "--dump-dom")
    assert any("undefinedFunction" in ln for ln in console)

    r, console = _chromium(tmp_path, page.as_uri(), "--dump-dom")
    assert r.returncode == 0 and not console, console
    assert 'class="main-svg"' in r.stdout  # Plotly drew its figures
    png = tmp_path / "shot.png"
    r, console = _chromium(tmp_path, page.as_uri(), f"--screenshot={png}",
                           "--window-size=1200,2400")
    assert not console, console
    import matplotlib.image as mpimg

    img = mpimg.imread(png)[..., :3]
    ink = (img.mean(axis=2) < 0.9).mean()
    assert img.std() > 0.05 and ink > 0.02, (img.std(), ink)  # not blank
