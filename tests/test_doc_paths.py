"""Every dotted ``bellopt.`` path the README and the docs name can be imported."""
from __future__ import annotations

import importlib
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
_PATH = re.compile(r"(?<![\w/.-])bellopt(?:\.[A-Za-z_]\w*)+")


def _documents():
    docs = ROOT / "docs"
    skip = {docs / "_build", docs / "generated", docs / "auto_examples"}
    files = [ROOT / "README.md"]
    for p in sorted(docs.rglob("*")):
        if p.suffix in (".rst", ".md") and not any(s in p.parents for s in skip):
            files.append(p)
    return files


def _named_paths() -> dict:
    """``{dotted path: first file naming it}``."""
    out = {}
    for f in _documents():
        for m in _PATH.finditer(f.read_text()):
            out.setdefault(m.group(0).rstrip("."), f.relative_to(ROOT))
    return out


PATHS = _named_paths()


def resolve(path: str):
    """The object a dotted path names: the longest importable module, then attributes."""
    parts = path.split(".")
    for k in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:k]))
        except ModuleNotFoundError:
            continue
        for name in parts[k:]:
            obj = getattr(obj, name)
        return obj
    raise ModuleNotFoundError(path)


def test_the_docs_name_paths():
    assert len(PATHS) > 50 and "bellopt.optimize.compare_launches" in PATHS


def test_a_wrong_path_is_caught():
    with pytest.raises(AttributeError):
        resolve("bellopt.optimize.no_such_function")


@pytest.mark.parametrize("path", sorted(PATHS))
def test_named_path_imports(path):
    try:
        resolve(path)
    except (ImportError, AttributeError) as exc:
        pytest.fail(f"{PATHS[path]} names {path}: {exc}")


_LINK = re.compile(r"\]\(([^)#\s]+)(?:#[^)]*)?\)")
_PROBLEM = re.compile(r"(?<![\w/.-])problems/[\w./-]+\.(?:toml|csv)")


def _missing_files() -> list:
    """Markdown links and ``problems/`` files the documents name that do not exist."""
    missing = []
    for f in _documents():
        text = f.read_text()
        for m in _LINK.finditer(text):
            target = m.group(1)
            if "://" not in target and not (f.parent / target).exists():
                missing.append(f"{f.relative_to(ROOT)} links {target}")
        for m in _PROBLEM.finditer(text):
            # NAME is the guides' placeholder for a user's own problem
            if "NAME" not in m.group(0) and not (ROOT / m.group(0)).exists():
                missing.append(f"{f.relative_to(ROOT)} names {m.group(0)}")
    return missing


def test_named_files_exist():
    assert _missing_files() == []


def test_a_missing_file_is_caught(tmp_path, monkeypatch):
    doc = tmp_path / "guide.md"
    doc.write_text("Run `bellopt solve problems/no_such.toml`; see [it](no_such.md).\n")
    monkeypatch.setattr(f"{__name__}._documents", lambda: [doc])
    monkeypatch.setattr(f"{__name__}.ROOT", tmp_path)
    assert _missing_files() == ["guide.md links no_such.md", "guide.md names problems/no_such.toml"]
