"""Every public function, class and method of the documented modules has a numpydoc docstring
that documents each of its parameters.

The modules are those of the API reference (the autosummary list in ``docs/api.rst``), so a
module added to the reference is checked from then on. Public names are a module's
``__all__``, or, without one, the names not starting with ``_`` that the module defines.
Parameters count as documented when they appear in the ``Parameters`` section (for a class
also in ``Attributes``, the style of the frozen dataclasses; ``x, y : float`` documents both).
"""
from __future__ import annotations

import importlib
import inspect
import re
import warnings
from functools import cached_property as functools_cached_property
from pathlib import Path

import pytest

docscrape = pytest.importorskip("numpydoc.docscrape", reason="numpydoc is not installed "
                                "(pip install '.[test]')")

API_RST = Path(__file__).resolve().parents[1] / "docs" / "api.rst"
#: The modules the reference must contain at least.
REQUIRED = ("bellopt", "bellopt.sim", "bellopt.classify", "bellopt.params", "bellopt.diagram",
            "bellopt.optimize", "bellopt.design")


def api_modules() -> list[str]:
    """Module names listed in the autosummary directive of docs/api.rst."""
    text = API_RST.read_text()
    block = text.split(".. autosummary::", 1)[1]
    return re.findall(r"^   (bellopt[\w.]*)\s*$", block, flags=re.M)


def _public_names(mod) -> list[str]:
    names = getattr(mod, "__all__", None)
    if names is not None:
        return list(names)
    return [n for n, v in vars(mod).items() if not n.startswith("_")
            and getattr(v, "__module__", None) == mod.__name__]


def _own_doc(obj) -> str | None:
    """The object's docstring; None for a dataclass's generated ``Name(field=...)`` text."""
    doc = inspect.getdoc(obj)
    if inspect.isclass(obj):
        doc = obj.__doc__
        if doc and doc.startswith(f"{obj.__name__}(") and hasattr(obj, "__dataclass_fields__"):
            return None
    return doc.strip() if doc and doc.strip() else None


def _documented(doc: str, sections) -> set[str]:
    """Names documented in the given sections of a numpydoc docstring."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # numpydoc warns on unknown sections; not our concern
        parsed = docscrape.NumpyDocString(doc)
    names = set()
    for sec in sections:
        for p in parsed[sec]:
            for n in p.name.split(","):
                names.add(n.strip().lstrip("*"))
    return names


def _params(func, skip_first: bool) -> list[str]:
    try:
        sig = inspect.signature(func)
    except (TypeError, ValueError):
        return []
    ps = list(sig.parameters.values())
    if skip_first and ps:
        ps = ps[1:]
    return [p.name for p in ps]


def _check_params(where, func, skip_first, docs, sections, out) -> None:
    """Report the parameters of ``func`` that none of ``docs`` documents."""
    names: set[str] = set()
    for doc in docs:
        try:
            names |= _documented(doc, sections)
        except ValueError as exc:  # numpydoc cannot parse it
            out.append(f"{where}: malformed numpydoc docstring ({' '.join(str(exc).split())[:120]})")
            return
    missing = [p for p in _params(func, skip_first) if p not in names]
    if missing:
        out.append(f"{where}: parameter(s) not documented: {', '.join(missing)}")


def _check_callable(where, func, skip_first, out, doc=None):
    doc = _own_doc(func) if doc is None else doc
    if doc is None:
        out.append(f"{where}: no docstring")
        return
    _check_params(where, func, skip_first, [doc], ("Parameters",), out)


def _check_class(where, cls, out):
    doc = _own_doc(cls)
    if doc is None:
        out.append(f"{where}: no docstring")
        return
    # A Protocol is never constructed: its generated __init__(*args, **kwargs) has no parameters to document.
    is_protocol = getattr(cls, "_is_protocol", False)
    if not issubclass(cls, BaseException) and not is_protocol and "__init__" in _mro_dict(cls):
        # Fields of a dataclass may be documented by the base class that declares them.
        docs = [doc] + [_own_doc(b) or "" for b in cls.__mro__[1:] if b.__module__ != "builtins"]
        _check_params(where, cls.__init__, True, docs, ("Parameters", "Attributes"), out)
    for name, member in vars(cls).items():
        if name.startswith("_"):
            continue
        if isinstance(member, property):
            if _own_doc(member.fget) is None:
                out.append(f"{where}.{name}: no docstring (property)")
            continue
        if isinstance(member, functools_cached_property):
            if _own_doc(member.func) is None:
                out.append(f"{where}.{name}: no docstring (property)")
            continue
        if isinstance(member, (staticmethod, classmethod)):
            func, skip = member.__func__, isinstance(member, classmethod)
        elif inspect.isfunction(member):
            func, skip = member, True
        else:
            continue
        # An override may inherit its docstring from the base class (as Sphinx shows it).
        doc_m = inspect.getdoc(getattr(cls, name))
        _check_callable(f"{where}.{name}", func, skip, out,
                        doc=doc_m.strip() if doc_m and doc_m.strip() else None)


def _mro_dict(cls) -> dict:
    """Attributes defined by the class or a base below ``object``."""
    d = {}
    for base in reversed(cls.__mro__[:-1]):
        if base.__module__ == "builtins":
            continue
        d.update(vars(base))
    return d


def offenders(module_names) -> list[str]:
    """One line per undocumented public object or parameter in the given modules."""
    out: list[str] = []
    seen: set[int] = set()  # a re-exported object is reported once, under its first name
    for modname in module_names:
        mod = importlib.import_module(modname)
        if _own_doc(mod) is None:
            out.append(f"{modname}: module has no docstring")
        for name in _public_names(mod):
            obj = getattr(mod, name, None)
            where = f"{modname}.{name}"
            if inspect.isclass(obj) or inspect.isfunction(obj):
                where = f"{obj.__module__}.{obj.__qualname__}"  # where to fix it
            if id(obj) in seen:
                continue
            if inspect.isclass(obj) or inspect.isfunction(obj):
                seen.add(id(obj))
            if obj is None and not hasattr(mod, name):
                out.append(f"{where}: listed in __all__ but missing")
            elif inspect.isclass(obj):
                _check_class(where, obj, out)
            elif inspect.isfunction(obj):
                _check_callable(where, obj, False, out)
    return out


def test_reference_lists_the_public_modules():
    listed = api_modules()
    assert set(REQUIRED) <= set(listed), f"docs/api.rst lacks {sorted(set(REQUIRED) - set(listed))}"


def test_every_public_object_and_parameter_is_documented():
    bad = offenders(api_modules())
    assert not bad, f"{len(bad)} docstring problem(s):\n" + "\n".join(bad)


def test_the_check_catches_omissions():
    """The checker itself finds a missing docstring, parameter, field and method docstring."""
    import sys
    import types
    from dataclasses import dataclass

    def documented(a, b):
        """Do it.

        Parameters
        ----------
        a : float
            First.
        """

    def bare(x):
        pass

    @dataclass(frozen=True)
    class Options:
        """Options.

        Attributes
        ----------
        tol : float
            Tolerance.
        """

        tol: float = 1.0
        steps: int = 3

        def run(self, n):
            return n

    mod = types.ModuleType("fake_mod", "A fake module.")
    for obj in (documented, bare, Options):
        obj.__module__, obj.__qualname__ = "fake_mod", obj.__name__
        setattr(mod, obj.__name__, obj)
    mod.__all__ = ["documented", "bare", "Options"]
    sys.modules["fake_mod"] = mod
    try:
        bad = offenders(["fake_mod"])
    finally:
        del sys.modules["fake_mod"]
    assert bad == ["fake_mod.documented: parameter(s) not documented: b",
                   "fake_mod.bare: no docstring",
                   "fake_mod.Options: parameter(s) not documented: steps",
                   "fake_mod.Options.run: no docstring"]
