"""The architecture as the code states it: imports run one way, ngpca <- arm <- experiments
<- studio <- cli, with no cycles, and only the studio imports viser. The rule and the import
reader live in ``scripts/layering.py``, which the documentation's Architecture page uses too."""

from __future__ import annotations

import pytest

from scripts.layering import LAYERS, ROOT, import_graph, imports, layer, module_name, sources

SOURCES = sources()


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(ROOT)))
def test_imports_run_one_way(path):
    own = layer(module_name(path))
    if own is None:  # app/__init__.py
        return
    for target in imports(path):
        other = layer(target)
        assert other is None or other <= own, \
            f"{module_name(path)} ({LAYERS[own]}) imports {target} ({LAYERS[other]})"


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(ROOT)))
def test_only_the_studio_imports_viser(path):
    if layer(module_name(path)) == LAYERS.index("app.studio"):
        return
    assert not any(t == "viser" or t.startswith("viser.") for t in imports(path))


def test_there_are_no_import_cycles():
    graph = import_graph()
    # resolve "from package import name" to the module when name is a submodule
    state: dict[str, int] = {}

    def visit(node: str, trail: list[str]) -> None:
        state[node] = 1
        for target in graph.get(node, ()):
            if target not in graph or target == node:
                continue
            if state.get(target) == 1:
                raise AssertionError(f"import cycle: {' -> '.join([*trail, node, target])}")
            if target not in state:
                visit(target, [*trail, node])
        state[node] = 2

    for module in graph:
        if module not in state:
            visit(module, [])


#: Inside ngpca the compiled kernels are the bottom: they may import numpy, numba and, for
#: the numpy reference, the potentials (eq. 2, 6) it shares with recall; nothing of ngpca
#: imports the sequence layer except the C export, which writes a sequence model, and the
#: synthetic demonstrations, sampled at the paper's period.
KERNELS_MAY_IMPORT = ("ngpca._kernels", "ngpca.potentials")
SEQUENCE_IMPORTERS = ("ngpca.sequence", "ngpca.export_c", "ngpca.datasets")


@pytest.mark.parametrize("path", sorted(ROOT.glob("ngpca/_kernels/**/*.py")),
                         ids=lambda p: str(p.relative_to(ROOT)))
def test_the_kernels_import_no_other_part_of_ngpca(path):
    for target in imports(path):
        if target == "ngpca" or target.startswith("ngpca."):
            assert target.startswith(KERNELS_MAY_IMPORT), f"{module_name(path)} imports {target}"


@pytest.mark.parametrize("path", sorted(ROOT.glob("ngpca/**/*.py")),
                         ids=lambda p: str(p.relative_to(ROOT)))
def test_the_library_below_the_sequences_does_not_import_them(path):
    if module_name(path).startswith(SEQUENCE_IMPORTERS):
        return
    assert not [t for t in imports(path) if t.startswith("ngpca.sequence")]


#: Inside the studio the controller parts draw in the panel only through the display side of
#: their folder (app.studio.views): the panels are imported by nothing but themselves and the
#: studio that builds them and hands each part its folder; a folder's panel imports no other
#: folder's (only what every widget starts with, placeholders).
PANELS = "app.studio.panels"
PANEL_IMPORTERS = (PANELS, "app.studio.app")
FOLDER_MAY_IMPORT = (f"{PANELS}.placeholders",)


def within(module: str, packages: tuple[str, ...]) -> bool:
    """Whether ``module`` is one of ``packages`` or inside one."""
    return any(module == p or module.startswith(p + ".") for p in packages)


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(ROOT)))
def test_only_the_studio_imports_the_panels(path):
    if within(module_name(path), PANEL_IMPORTERS):
        return
    assert not [t for t in imports(path) if within(t, (PANELS,))], \
        f"{module_name(path)} imports the panel: hand it its folder's view instead"


@pytest.mark.parametrize("path", sorted(ROOT.glob("app/studio/panels/*.py")),
                         ids=lambda p: str(p.relative_to(ROOT)))
def test_a_folder_of_the_panel_imports_no_other_folder(path):
    own = module_name(path)
    if own == PANELS:  # the composition builds every folder
        return
    others = [t for t in imports(path) if within(t, (PANELS,)) and t != own
              and t not in FOLDER_MAY_IMPORT]
    assert not others, f"{own} imports {others}"


def test_the_panel_has_one_module_per_folder():
    folders = sorted(p.stem for p in (ROOT / "app" / "studio" / "panels").glob("*.py"))
    assert folders == ["__init__", "experiments", "files", "placeholders", "reproduce",
                       "teach", "train"]


def test_no_module_is_named_with_a_studio_prefix():
    assert not [p for p in SOURCES if p.name.startswith("studio_")]
    top = sorted(p.name for p in (ROOT / "app").glob("*.py"))
    assert top == ["__init__.py", "cli.py", "resources.py"]


def test_every_package_is_in_the_wheel():
    """A package folder missing from pyproject's list installs without it (the studio's
    panels once did: the installed app could not start)."""
    import tomllib

    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
                 ["packages"])
    found = {".".join(p.parent.relative_to(ROOT).parts)
             for top in ("ngpca", "app") for p in (ROOT / top).rglob("__init__.py")}
    assert found <= listed, f"not in pyproject.toml's packages: {sorted(found - listed)}"
