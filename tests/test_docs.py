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


def test_a_results_page_keeps_its_table_whole_and_says_how_it_was_made():
    from benchmarks.markdown import page

    printed = ("### Part\n\n| a | b |\n| --- | --- |\n| 1 | 2 |\n"
               "    square 2 mm: a problem\n| 3 | 4 |\n\ntotal 2\n")
    text = page("Title", "What it measures.", printed, "python -m benchmarks.x", (1.5, 2.25))
    lines = text.splitlines()
    rows = [i for i, line in enumerate(lines) if line.startswith("|")]
    assert rows == list(range(rows[0], rows[0] + 4))  # no line breaks the table
    assert lines[-1] == "- square 2 mm: a problem"
    assert "\n## Part\n" in text  # under the page's title
    assert "`python -m benchmarks.x`" in text and "1.50 before, 2.25 after" in text
