"""bellopt's own imports point one way.

The import graph is read from the source (the AST), imports inside functions included: no
circle between modules, every import goes down the layer order stated in
``docs/develop.rst``, and an import of bellopt's own modules inside a function is left only
with its reason in a ``# lazy: ...`` comment on the line, on the line above, or above the
block of imports it heads.
"""
from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "bellopt"
#: The layers, lowest first; a module may import its own layer and the layers before it.
#: ``docs/develop.rst`` states the same order (checked below).
LAYERS = ("_startup", "_progress", "_interrupt", "_units", "_jacobian", "_io", "params", "bells", "_parallel",
          "schemes", "sim", "_periodicity", "classify", "loads", "replay", "orbit", "launches",
          "diagram", "continuation", "robust", "optimize", "control", "identify", "design",
          "report", "cli", "__main__")
_LAZY = re.compile(r"#\s*lazy:\s*\S")


def _modules() -> dict:
    """``{dotted name: (path, is_package)}`` of every module of the package."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        is_pkg = parts[-1] == "__init__"
        if is_pkg:
            parts = parts[:-1]
        out[".".join(parts)] = (path, is_pkg)
    return out


MODULES = _modules()


def _targets(name: str, is_pkg: bool, node) -> list:
    """The bellopt modules an import statement names (the nearest existing module)."""
    if isinstance(node, ast.Import):
        names = [a.name for a in node.names]
    else:
        if node.level:
            base = name.split(".")[: None if is_pkg else -1]
            base = base[: len(base) - (node.level - 1)]
            prefix = ".".join(base + ([node.module] if node.module else []))
        else:
            prefix = node.module or ""
        names = [f"{prefix}.{a.name}" if f"{prefix}.{a.name}" in MODULES else prefix
                 for a in node.names]
    out = []
    for t in names:
        if t != "bellopt" and not t.startswith("bellopt."):
            continue
        while t not in MODULES and "." in t:
            t = t.rsplit(".", 1)[0]
        if t != name:
            out.append(t)
    return out


SOURCES = {name: path.read_text() for name, (path, _) in MODULES.items()}


def _imports() -> list:
    """``[(module, imported module, line, inside a function)]`` of the whole package."""
    out = []
    for name, (path, is_pkg) in MODULES.items():
        tree = ast.parse(SOURCES[name], filename=str(path))

        def visit(node, in_function, name=name, is_pkg=is_pkg):
            for child in ast.iter_child_nodes(node):
                if isinstance(child, (ast.Import, ast.ImportFrom)):
                    out.extend((name, t, child.lineno, in_function)
                               for t in _targets(name, is_pkg, child))
                visit(child, in_function or isinstance(child, (ast.FunctionDef,
                                                                ast.AsyncFunctionDef)))

        visit(tree, False)
    return out


IMPORTS = _imports()


def _circles(edges) -> list:
    """Strongly connected components of more than one module (Tarjan)."""
    graph = {}
    for a, b in edges:
        graph.setdefault(a, set()).add(b)
    index, low, stack, on, found = {}, {}, [], set(), []

    def connect(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                connect(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            connect(v)
    return found


def test_the_graph_is_read():
    # guards the checks below against an empty graph (a broken reader passes them all)
    assert len(MODULES) > 80 and len(IMPORTS) > 500
    assert any(f for *_, f in IMPORTS), "no import inside a function found"
    assert ("bellopt.optimize.launch", "bellopt.orbit.phases") in {(a, b) for a, b, *_ in IMPORTS}


def test_circle_detection_finds_a_planted_circle():
    assert _circles([("a", "b"), ("b", "c"), ("c", "a"), ("c", "d")]) == [["a", "b", "c"]]
    assert _circles([("a", "b"), ("b", "c")]) == []


def test_no_import_circle_between_modules():
    circles = _circles({(a, b) for a, b, *_ in IMPORTS})
    assert not circles, "import circles (function-level imports counted): " + "; ".join(
        " <-> ".join(c) for c in circles)


def _layer(module: str) -> str:
    return module.split(".")[1] if "." in module else ""


def test_imports_go_down_the_layers():
    assert {_layer(m) for m in MODULES} - {""} <= set(LAYERS), "a new layer: add it to LAYERS"
    rank = {name: i for i, name in enumerate(LAYERS)}
    wrong = [f"{a}:{line} imports {b}" for a, b, line, _ in IMPORTS
             if b != "bellopt" and a != "bellopt"
             and rank[_layer(b)] > rank[_layer(a)]]
    assert not wrong, "imports against the layer order:\n" + "\n".join(wrong)


def test_the_docs_state_the_same_layer_order():
    text = (ROOT / "docs" / "develop.rst").read_text()
    line = next(ln for ln in text.splitlines() if ln.strip().startswith(LAYERS[0] + " ->"))
    stated = [s.strip() for s in line.split("->")]
    assert stated == [s for s in LAYERS if s != "__main__"]


def test_function_level_imports_say_why():
    lines = {name: text.splitlines() for name, text in SOURCES.items()}
    unexplained = []
    for name, line, in_function in sorted({(a, ln, f) for a, _, ln, f in IMPORTS}):
        if not in_function:
            continue
        src = lines[name]
        k = line - 1  # climb a block of consecutive imports to the comment above it
        while not _LAZY.search(src[k]) and k > 0 and (
                src[k - 1].strip().startswith(("from ", "import ")) or _LAZY.search(src[k - 1])):
            k -= 1
            if _LAZY.search(src[k]):
                break
        if not _LAZY.search(src[k]) and not (k > 0 and _LAZY.search(src[k - 1])):
            unexplained.append(f"{MODULES[name][0].relative_to(ROOT)}:{line}: {src[line - 1].strip()}")
    assert not unexplained, ("imports of bellopt inside functions without a '# lazy: <reason>' "
                             "comment:\n" + "\n".join(unexplained))
