"""Count the public definitions of the library and the app that have no docstring.

``python -m scripts.docstrings`` lists them (``path:line name``) and prints the count;
``tests/test_docs.py`` holds it at zero. Public: a module, class, function or method whose
name, and every name above it (the module's path included), has no leading underscore;
dunder methods are left out (numpydoc documents ``__init__``'s parameters on the class).
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

from scripts.layering import ROOT, sources


def is_public(name: str) -> bool:
    """Whether a name is public (no leading underscore)."""
    return not name.startswith("_")


def undocumented(path: Path, root: Path = ROOT) -> list[str]:
    """``path:line name`` of every public definition in ``path`` without a docstring."""
    relative = path.relative_to(root)
    if not all(is_public(part) for part in relative.with_suffix("").parts
               if part != "__init__"):
        return []
    tree = ast.parse(path.read_text())
    missing = [] if ast.get_docstring(tree) else [f"{relative}:1 (module)"]

    def visit(body: list[ast.stmt], prefix: str) -> None:
        for node in body:
            if isinstance(node, ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef) and \
                    is_public(node.name):
                if ast.get_docstring(node) is None:
                    missing.append(f"{relative}:{node.lineno} {prefix}{node.name}")
                if isinstance(node, ast.ClassDef):
                    visit(node.body, f"{prefix}{node.name}.")

    visit(tree.body, "")
    return missing


def all_undocumented(root: Path = ROOT) -> list[str]:
    """Every public definition of ``ngpca`` and ``app`` without a docstring."""
    return [entry for path in sources(root) for entry in undocumented(path, root)]


if __name__ == "__main__":
    found = all_undocumented()
    print("\n".join(found))
    print(f"{len(found)} public definitions without a docstring")
    sys.exit(1 if found else 0)
