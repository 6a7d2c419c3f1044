"""The import layers of the code, read from the source: one place for the rule that
``tests/test_layout.py`` enforces and that the documentation's Architecture page shows.

Each layer may import only itself and the layers before it:
``ngpca <- app.resources <- app.arm <- app.experiments <- app.studio <- app.cli``.
Nothing here imports the code it reads: imports are found with :mod:`ast`, lazy ones
(inside functions) included.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LAYERS = ["ngpca", "app.resources", "app.arm", "app.experiments", "app.studio", "app.cli"]
"""The layers in import order: each may import only itself and the ones before it."""
THIRD_PARTY = {
    "ngpca": "numpy, scipy, numba",
    "app.resources": "`ngpca`",
    "app.arm": "`ngpca`, yourdfpy, trimesh",
    "app.experiments": "the above, matplotlib",
    "app.studio": "everything above, viser",
    "app.cli": "everything above",
}
"""What each layer may import besides the layers before it, as the design states it."""


def sources(root: Path = ROOT) -> list[Path]:
    """Every Python file of the library and the app, sorted."""
    return sorted([*root.glob("ngpca/**/*.py"), *root.glob("app/**/*.py")])


def module_name(path: Path, root: Path = ROOT) -> str:
    """The dotted module name of a source file (``ngpca/sequence/__init__.py`` ->
    ``ngpca.sequence``)."""
    parts = list(path.relative_to(root).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def is_module(name: str, root: Path = ROOT) -> bool:
    """Whether the dotted ``name`` is a module or package of this repository."""
    path = root.joinpath(*name.split("."))
    return path.with_suffix(".py").is_file() or (path / "__init__.py").is_file()


def imports(path: Path, root: Path = ROOT) -> set[str]:
    """Every module ``path`` imports, at any depth of the file (lazy imports included)."""
    tree = ast.parse(path.read_text())
    package = module_name(path, root) if path.name == "__init__.py" else \
        module_name(path, root).rpartition(".")[0]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
            if not node.level:
                base = node.module
            elif node.module:
                base = f"{base}.{node.module}"
            # "from package import submodule" imports the submodule
            submodules = [f"{base}.{a.name}" for a in node.names
                          if is_module(f"{base}.{a.name}", root)]
            found.update(submodules or [base])
    return found


def layer(module: str) -> int | None:
    """The index in :data:`LAYERS` of the layer ``module`` belongs to, or None (a module
    outside the layers, such as ``app`` itself or a third-party one)."""
    for i, prefix in enumerate(LAYERS):
        if module == prefix or module.startswith(prefix + "."):
            return i
    return None


def import_graph(root: Path = ROOT) -> dict[str, set[str]]:
    """Each module of the layers and the modules of the layers it imports."""
    return {module_name(p, root): {t for t in imports(p, root) if layer(t) is not None}
            for p in sources(root)}


def top_level(module: str) -> str:
    """The top-level name of an import (``numpy.linalg`` -> ``numpy``)."""
    return module.partition(".")[0]
