"""Pages made from the code at build time, so that they cannot drift from it.

* ``api/generated/MODULE.rst``: one page per public module of ``ngpca`` and ``app``, found
  by walking the source tree (a module that is added, moved or split documents itself;
  private modules, with a leading underscore, are left out), each with its submodules;
* ``_generated/equations.md``: for each of the paper's equations, the public functions and
  classes whose docstrings cite it (``eq. 10``, ``eqs. 8-11``, ``eq. 9, 16, 21``);
* ``_generated/layers.md``: the import layers of ``scripts/layering.py`` (the rule that
  ``tests/test_layout.py`` enforces), every module of each layer with the first line of its
  docstring, and which layers it imports, all read from the source with :mod:`ast`.
"""

from __future__ import annotations

import ast
import re
import sys
from collections import Counter
from pathlib import Path

from sphinx.pycode import ModuleAnalyzer

from scripts.layering import (
    LAYERS,
    ROOT,
    THIRD_PARTY,
    import_graph,
    imports,
    layer,
    module_name,
    sources,
    top_level,
)

DOCS = Path(__file__).resolve().parents[1]
OUT = DOCS / "_generated"
API = DOCS / "api" / "generated"
PACKAGES = ("ngpca", "app")


def public_modules() -> list[str]:
    """Every public module and package of :data:`PACKAGES`, from the source tree, sorted."""
    names = {module_name(p) for p in sources() if p.parent.name != "__pycache__"}
    return sorted(n for n in names if n.partition(".")[0] in PACKAGES
                  and not any(part.startswith("_") for part in n.split(".")))


def undocumented_constants(module: str) -> list[tuple[str, str]]:
    """The public names a module assigns at its top level without a doc comment (autodoc
    documents only those with one) and the source of their values, in the order of the
    source."""
    path = ROOT.joinpath(*module.split("."))
    path = path / "__init__.py" if path.is_dir() else path.with_suffix(".py")
    source = path.read_text()
    found: dict[str, str] = {}
    for node in ast.parse(source).body:
        targets = node.targets if isinstance(node, ast.Assign) else \
            [node.target] if isinstance(node, ast.AnnAssign) else []
        for target in targets:
            if isinstance(target, ast.Name) and not target.id.startswith("_") and \
                    node.value is not None:
                found.setdefault(target.id, " ".join(
                    ast.get_source_segment(source, node.value).split()))
    documented = {name for (_, name) in ModuleAnalyzer.for_module(module).find_attr_docs()}
    return [(n, v) for n, v in found.items() if n not in documented and n != "__all__"]


def api_page(module: str, modules: list[str]) -> str:
    """The reST page of one module: its docstring and members, then its submodules."""
    children = [m for m in modules if m.rpartition(".")[0] == module]
    lines = [module, "=" * len(module), "", f".. automodule:: {module}", ""]
    for name, value in undocumented_constants(module):  # declared, not imported: no docstring
        lines += [f".. py:data:: {name}", f"   :module: {module}"]
        if len(value) <= 80:
            lines.append(f"   :value: {value}")
        lines.append("")
    if children:
        lines += [".. rubric:: Modules", "", ".. toctree::", "   :maxdepth: 1", ""]
        lines += [f"   {child}" for child in children]
        lines.append("")
    return "\n".join(lines)


def summary(path: Path) -> str:
    """The first sentence of a module's docstring, on one line."""
    doc = ast.get_docstring(ast.parse(path.read_text())) or ""
    first = " ".join(doc.split("\n\n")[0].split())
    first = re.sub(r":\w+:`~?([^`]+)`", r"``\1``", first)  # roles as plain code
    return first.replace("``", "`").replace("|", "\\|")


def external(paths: list[Path]) -> list[str]:
    """The third-party packages these files import (not the standard library, not ours)."""
    ours = {top_level(name) for name in LAYERS} | {"app"}
    found = {top_level(t) for p in paths for t in imports(p)}
    return sorted(found - ours - set(sys.stdlib_module_names) - {"__future__"})


def layers_page() -> str:
    """The Architecture page's generated part, as MyST Markdown."""
    files = {module_name(p): p for p in sources()}
    graph = import_graph()
    arrow = " ← ".join(f"`{name}`" for name in LAYERS)
    lines = [
        f"Imports run one way: {arrow}. Each layer may import only itself and the layers "
        "before it; `tests/test_layout.py` fails on an import against that direction, on any "
        "import cycle (lazy imports inside functions included) and on viser outside the "
        "studio. This page is generated from the same rule and the same reading of the "
        "source (`scripts/layering.py`) on every build.",
        "",
        "| layer | modules | may import | imports in the code (third-party) |",
        "| --- | ---: | --- | --- |",
    ]
    by_layer: dict[int, list[str]] = {i: [] for i in range(len(LAYERS))}
    for name in files:
        if layer(name) is not None:
            by_layer[layer(name)].append(name)
    for i, name in enumerate(LAYERS):
        third = ", ".join(external([files[m] for m in by_layer[i]])) or "—"
        lines.append(f"| `{name}` | {len(by_layer[i])} | {THIRD_PARTY[name]} | {third} |")
    edges = Counter((layer(a), layer(b)) for a, targets in graph.items() for b in targets
                    if layer(a) != layer(b))
    lines += ["", "Imports between layers, counted as (importing module, imported module) "
              "pairs; every one points to an earlier layer:", "",
              "| from \\ to | " + " | ".join(f"`{n}`" for n in LAYERS) + " |",
              "| --- |" + " ---: |" * len(LAYERS)]
    for i, name in enumerate(LAYERS):
        cells = [str(edges[(i, j)]) if edges[(i, j)] else "" for j in range(len(LAYERS))]
        lines.append(f"| `{name}` | " + " | ".join(cells) + " |")
    for i, name in enumerate(LAYERS):
        lines += ["", f"## `{name}`", "", "| module | what it holds | imports from the layers |",
                  "| --- | --- | --- |"]
        for module in sorted(by_layer[i]):
            used = sorted({LAYERS[layer(t)] for t in graph[module] if t != module})
            lines.append(f"| `{module}` | {summary(files[module])} | "
                         f"{', '.join(f'`{u}`' for u in used) or '—'} |")
    return "\n".join(lines) + "\n"


EQUATION = re.compile(r"\beqs?\.\s*((?:\d+\s*(?:[-–,]|and)?\s*)+)")


def cited(doc: str) -> set[int]:
    """The equation numbers a docstring cites: ``eq. 9-11, 15`` -> {9, 10, 11, 15}."""
    found: set[int] = set()
    for match in EQUATION.finditer(doc):
        for part in re.split(r",|and", match.group(1)):
            bounds = [int(n) for n in re.findall(r"\d+", part)]
            if len(bounds) == 2 and bounds[0] < bounds[1] <= 21:
                found.update(range(bounds[0], bounds[1] + 1))
            found.update(n for n in bounds if 1 <= n <= 21)
    return found


def equations_page() -> str:
    """Equation number -> the public definitions citing it, as a MyST table."""
    citing: dict[int, list[str]] = {}
    for module in public_modules():
        path = ROOT.joinpath(*module.split("."))
        path = path / "__init__.py" if path.is_dir() else path.with_suffix(".py")

        def visit(body, prefix):
            for node in body:
                if isinstance(node, ast.ClassDef | ast.FunctionDef) and \
                        not node.name.startswith("_"):
                    for n in cited(ast.get_docstring(node) or ""):
                        citing.setdefault(n, []).append(f"{prefix}{node.name}")
                    if isinstance(node, ast.ClassDef):
                        visit(node.body, f"{prefix}{node.name}.")

        visit(ast.parse(path.read_text()).body, f"{module}.")
    lines = ["| eq. | cited by (public functions and classes) |", "| ---: | --- |"]
    for n in sorted(citing):
        names = ", ".join(f"{{py:obj}}`~{name}`" for name in sorted(set(citing[n])))
        lines.append(f"| {n} | {names} |")
    return "\n".join(lines) + "\n"


def write_if_changed(path: Path, text: str) -> None:
    """Write ``text`` unless the file already holds it (so Sphinx rebuilds only on change)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.is_file() or path.read_text() != text:
        path.write_text(text)


def generate(app, config) -> None:  # noqa: ARG001 - Sphinx's event signature
    """Write the generated pages (the ``config-inited`` event: before Sphinx looks for the
    documents, so that a module that went away takes its page with it)."""
    write_if_changed(OUT / "layers.md", layers_page())
    write_if_changed(OUT / "equations.md", equations_page())
    modules = public_modules()
    API.mkdir(parents=True, exist_ok=True)
    for stale in set(API.glob("*.rst")) - {API / f"{m}.rst" for m in modules}:
        stale.unlink()  # a module that moved or went away
    for module in modules:
        write_if_changed(API / f"{module}.rst", api_page(module, modules))


def setup(app):
    """Register the generator with Sphinx."""
    app.connect("config-inited", generate)
    return {"parallel_read_safe": True, "parallel_write_safe": True, "version": "1"}


if __name__ == "__main__":  # print the pages, e.g. to check them by eye
    print(layers_page())
    print(equations_page())
