"""Cross-references resolved the way Python resolves the name.

The API reference documents each object once, where it is defined
(``ngpca.sequence.reproduce.rollout``). A docstring may name it as its readers import it:
through a package that re-exports it (``ngpca.sequence.rollout``, ``ngpca.NGPCA``) or by
the name the module imported (``NGPCA`` in a module that did ``from ngpca import NGPCA``).
When Sphinx finds no target, this looks the name up in the referring module (or imports it
from its dotted path) and, if the object found is documented under its defining name,
points the reference there. Private objects (a leading underscore anywhere in the name,
such as the compiled kernels) are not in the reference: a reference to one that Python
finds is shown as code, without a link. A name Python cannot find stays a broken reference.
"""

from __future__ import annotations

import importlib
import inspect


def lookup(name: str, module: str | None) -> object | None:
    """The object ``name`` means in ``module`` (or, as a dotted path, anywhere); None."""
    parts = name.split(".")
    candidates = []
    if module:
        candidates.append((module, parts))
    candidates += [(".".join(parts[:i]), parts[i:]) for i in range(len(parts), 0, -1)]
    for base, rest in candidates:
        try:
            obj = importlib.import_module(base)
        except ImportError:
            continue
        try:
            for attr in rest:
                obj = getattr(obj, attr)
        except AttributeError:
            continue
        return obj
    return None


def defining_name(obj: object, name: str) -> str | None:
    """The dotted name under which ``obj`` is documented (where it is defined)."""
    if inspect.ismodule(obj):
        return obj.__name__
    owner = inspect.unwrap(obj) if callable(obj) else obj
    if isinstance(obj, property):
        owner = obj.fget
    module = getattr(owner, "__module__", None)
    qualname = getattr(owner, "__qualname__", None)
    if module and qualname and "<locals>" not in qualname:
        return f"{module}.{qualname}"
    return None


def home_of(value: object, name: str, domain) -> str | None:
    """The documented module constant called ``name`` that holds this very ``value``."""
    for full in domain.objects:
        head, _, last = full.rpartition(".")
        if last == name and domain.objects[full].objtype == "data":
            try:
                if getattr(importlib.import_module(head), name) is value:
                    return full
            except (ImportError, AttributeError):
                continue
    return None


def is_private(name: str) -> bool:
    """Whether a dotted name passes through a private module or object."""
    return any(part.startswith("_") and not part.startswith("__")
               for part in name.split("."))


def resolve(app, env, node, contnode):
    """The ``missing-reference`` event: the reference re-pointed at the defining name."""
    if node.get("refdomain") != "py":
        return None
    target = node["reftarget"]
    module = node.get("py:module")
    context = [module]
    if node.get("py:class") and module:
        context.insert(0, f"{module}.{node['py:class']}")
    domain = env.get_domain("py")
    for scope in context:
        obj = lookup(target, scope)
        if obj is None and module and target.startswith("_"):  # a lazily imported module
            obj = lookup(f"{module.rpartition('.')[0]}.{target}", None)
        if obj is None:
            continue
        full = defining_name(obj, target)
        if is_private(full or target):
            return contnode
        if full is None:  # a constant or an attribute: its module's name for it
            head, _, last = target.rpartition(".")
            owner = lookup(head, scope) if head else importlib.import_module(scope)
            owner_name = getattr(owner, "__name__", None) if inspect.ismodule(owner) else \
                defining_name(owner, head)
            full = f"{owner_name}.{last}" if owner_name else None
        if full is None or full == target:
            continue
        if full not in domain.objects:  # a constant imported from where it is defined
            full = home_of(obj, full.rpartition(".")[2], domain) or full
        found = domain.resolve_any_xref(env, node["refdoc"], app.builder, full, node,
                                        contnode)
        for role, ref in found:
            if role.split(":")[-1] in {"class", "func", "meth", "mod", "data", "attr",
                                       "exc", "obj", "property", "function", "method",
                                       "module", "exception", "attribute"}:
                return ref
    return None


def setup(app):
    """Register the resolver with Sphinx."""
    app.connect("missing-reference", resolve)
    return {"parallel_read_safe": True, "parallel_write_safe": True, "version": "1"}
