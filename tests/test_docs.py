"""The documentation's front door: every public definition has a docstring, the README stays
a front page, and the Architecture page lists every module the layers hold."""

from __future__ import annotations

import importlib.util

import pytest

from scripts.docstrings import all_undocumented
from scripts.layering import LAYERS, ROOT, module_name, sources

README_LINES = 150


def test_every_public_definition_has_a_docstring():
    assert all_undocumented() == []


def test_the_readme_is_a_front_page():
    lines = (ROOT / "README.md").read_text().splitlines()
    assert len(lines) <= README_LINES, f"README.md has {len(lines)} lines; the lab notebook " \
        "goes to CHANGELOG.md, the guide to docs/"


@pytest.mark.skipif(importlib.util.find_spec("sphinx") is None, reason="the docs extra")
def test_the_architecture_page_names_every_module_in_its_layer():
    import sys
    sys.path.insert(0, str(ROOT / "docs" / "_ext"))
    from generated_pages import layers_page

    page = layers_page()
    for path in sources():
        name = module_name(path)
        if name != "app":
            assert f"| `{name}` |" in page
    for name in LAYERS:
        assert f"## `{name}`" in page
