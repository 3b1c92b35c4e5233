"""Sphinx configuration of the bellopt documentation.

Build: ``pip install '.[docs]' && sphinx-build -W -b html docs docs/_build/html``.
No network access is needed (intersphinx is off).
"""
import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))  # document this tree, not an installed copy
os.environ.setdefault("MPLBACKEND", "Agg")

import bellopt  # noqa: E402

project = "bellopt"
author = "the bellopt developers"
copyright = "the bellopt developers"  # noqa: A001
release = bellopt.__version__
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
    "myst_parser",  # guide pages on the newer features are Markdown
]

templates_path = ["_templates"]
exclude_patterns = ["_build", "**.ipynb_checkpoints", "auto_examples/*.ipynb",
                    "auto_examples/*.py", "auto_examples/*.zip", "auto_examples/*.json",
                    "auto_examples/*.md5"]
root_doc = "index"

# -- API reference ------------------------------------------------------------
# Each public module gets one page from _templates/autosummary/module.rst;
# adding a module to the reference is one line in api.rst.
autosummary_generate = True
autosummary_ignore_module_all = False  # a module's __all__ says what is public
autosummary_imported_members = False
autodoc_default_options = {"members": True, "member-order": "bysource"}
autodoc_typehints = "none"  # numpydoc sections carry the types and units
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
numpydoc_validation_checks = set()  # tests/test_docstrings.py does the checking

# -- examples gallery ---------------------------------------------------------
# `-D plot_gallery=0` renders the gallery without running the examples.
sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples"),
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
    "matplotlib_animations": False,
    "show_memory": False,
    "reset_modules": ("matplotlib",),
    "only_warn_on_example_error": False,
}

# -- HTML -----------------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_title = f"bellopt {release}"
html_static_path = []
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "secondary_sidebar_items": ["page-toc"],
    "footer_start": ["copyright"],
    "footer_end": ["sphinx-version"],
}
html_show_sourcelink = False

# Off: no network access during builds (and -W would turn a failed fetch into an error).
intersphinx_mapping = {}

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
myst_heading_anchors = 3
