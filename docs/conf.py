"""Sphinx configuration of the NGPCA Studio documentation.

Build (from the repository root, as ``scripts/test.sh`` does, warnings as errors)::

    python -m sphinx -W --keep-going -n -b html docs docs/_build/html

Nothing is fetched from the network: no intersphinx, and the gallery runs the examples here.
"""

from __future__ import annotations

import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path[:0] = [str(ROOT), str(DOCS / "_ext")]

project = "NGPCA Studio"
author = "NGPCA Studio contributors"
copyright = "2026, NGPCA Studio contributors"  # noqa: A001 - Sphinx's name
release = version = __import__("ngpca").__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "sphinx-mathjax-offline",  # MathJax shipped with the site: the formulas show offline too
    "numpydoc",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
    "generated_pages",
    "python_names",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "_generated/*.md", "**/README.md", "Thumbs.db", ".DS_Store"]

html_theme = "furo"
html_title = "NGPCA Studio"
html_static_path: list[str] = []

# every cross-reference must resolve (the only exceptions are listed in nitpick_ignore)
nitpicky = True
# external objects a docstring names; without intersphinx (no network at build time) they
# cannot resolve
nitpick_ignore = [("py:mod", "importlib.resources"), ("py:func", "numpy.triu_indices"),
                  ("py:class", "collections.abc.Callable"), ("py:class", "threading.Event"),
                  ("py:class", "numpy.ndarray")]
myst_enable_extensions = ["dollarmath", "colon_fence", "deflist"]
myst_heading_anchors = 3

autodoc_default_options = {"members": True, "show-inheritance": True,
                           "member-order": "bysource", "undoc-members": True,
                           "ignore-module-all": True}  # each object once, where defined
autodoc_typehints = "none"  # the numpydoc sections say the types, with shapes
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False

sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples"),
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/",  # run every example (they are short), not only plot_*.py
    "within_subsection_order": "FileNameSortKey",
    "download_all_examples": False,
    "remove_config_comments": True,
    "matplotlib_animations": False,
    "image_scrapers": ("matplotlib",),
    "reset_modules": ("matplotlib",),
}

PROJECT = ("ngpca", "app")


def skip_foreign(app, what, name, obj, skip, options):  # noqa: ARG001 - Sphinx's signature
    """Leave out what a module imported from elsewhere (numpy's, scipy's classes)."""
    module = getattr(obj, "__module__", None)
    if isinstance(module, str) and what == "module" and \
            module.partition(".")[0] not in PROJECT:
        return True
    return None


def setup(app):
    """Connect the member filter."""
    app.connect("autodoc-skip-member", skip_foreign)
