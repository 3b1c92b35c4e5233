"""The Python snippets of the README and the guides parse, and their imports resolve.

Running every snippet would take minutes (they launch optimisations); their import
lines are what goes stale when the package layout changes, so those are executed.
"""
from __future__ import annotations

import ast
import re
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md")),
         *sorted((ROOT / "docs" / "guide").glob("*.rst")), *sorted((ROOT / "docs").glob("*.rst"))]
_MD = re.compile(r"^```python\n(.*?)^```", re.S | re.M)
_RST = re.compile(r"^\.\. code-block:: python\n\n((?:(?:   .*)?\n)+)", re.M)


def _snippets():
    for page in PAGES:
        text = page.read_text()
        for m in (_MD if page.suffix == ".md" else _RST).finditer(text):
            code = textwrap.dedent(m.group(1))
            line = text[:m.start()].count("\n") + 1
            yield pytest.param(code, id=f"{page.relative_to(ROOT)}:{line}")


SNIPPETS = list(_snippets())


def test_the_pages_have_snippets():
    assert len(SNIPPETS) >= 3, [p.name for p in PAGES]


@pytest.mark.parametrize("code", SNIPPETS)
def test_snippet_parses_and_imports_resolve(code):
    tree = ast.parse(code)
    imports = [n for n in ast.walk(tree) if isinstance(n, (ast.Import, ast.ImportFrom))]
    exec(compile(ast.Module(body=imports, type_ignores=[]), "<snippet>", "exec"), {})
