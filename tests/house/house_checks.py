"""Checks that keep the house honest (in the spirit of python-control's docstring test).

* every public function's and class's documented arguments (a Google-style ``Args:`` section)
  are the parameters of its signature, and all of them: a docstring that documents an argument
  the function does not take, or omits one it takes, is drift;
* a dataclass's documented ``Attributes:`` exist;
* every ``__all__`` names what its module defines, and lists every name that another module
  of the project imports from it (a private name, ``_x``, is imported from a module only by its
  twin tests, and is allowed);
* nothing exported is unused: each name of a module's ``__all__`` is imported or mentioned by
  another file of the project (the package, tests, benchmarks, notebooks, examples, the README),
  or is re-exported by its package's ``__init__`` (the public API, whose names are the users'),
  or is part of another export's signature (a return or argument type, a default value, a base
  class: a user meets it through that export);
  a package's own ``__all__`` is that API and need only name what it defines.

The functions return lists of problems (strings), so a test can assert an empty list and a
fixture can show that a broken package is caught.
"""

from __future__ import annotations

import ast
import dataclasses
import importlib
import inspect
import re
import sys
from collections.abc import Iterable, Iterator
from pathlib import Path

_SECTION = re.compile(r"^(\s*)(Args|Arguments|Parameters|Attributes):\s*$")
_OTHER_SECTION = re.compile(
    r"^\s*(Returns|Yields|Raises|Examples?|Notes?|Attributes|Args|Arguments|Parameters|"
    r"See Also|References|Warns?):\s*$"
)
_ENTRY = re.compile(r"^(\s*)(\*{0,2}[A-Za-z_]\w*(?:\s*,\s*\*{0,2}[A-Za-z_]\w*)*)\s*(\([^)]*\))?:")


def documented(docstring: str | None, section: str = "Args") -> list[str] | None:
    """The names a Google-style section documents (None: no such section)."""
    if not docstring:
        return None
    lines = inspect.cleandoc(docstring).splitlines()
    names: list[str] | None = None
    i = 0
    while i < len(lines):
        match = _SECTION.match(lines[i])
        aliases = ("Args", "Arguments", "Parameters") if section == "Args" else (section,)
        if match is None or match.group(2) not in aliases:
            i += 1
            continue
        names = [] if names is None else names
        indent = len(match.group(1))
        entry_indent = None
        i += 1
        while i < len(lines):
            line = lines[i]
            if not line.strip():
                i += 1
                continue
            width = len(line) - len(line.lstrip())
            if width <= indent or _OTHER_SECTION.match(line):
                break
            if entry_indent is None:
                entry_indent = width
            if width == entry_indent:
                entry = _ENTRY.match(line)
                if entry:
                    names += [n.strip().lstrip("*") for n in entry.group(2).split(",")]
            i += 1
    return names


def _parameters(obj) -> list[str] | None:
    try:
        signature = inspect.signature(obj)
    except (TypeError, ValueError):
        return None
    return [name for name in signature.parameters if name not in ("self", "cls")]


def _public_members(module) -> Iterator[tuple[str, object]]:
    for name, obj in vars(module).items():
        if name.startswith("_") or getattr(obj, "__module__", None) != module.__name__:
            continue
        if inspect.isfunction(obj) or inspect.isclass(obj):
            yield f"{module.__name__}.{name}", obj
        if inspect.isclass(obj):
            for method_name, method in vars(obj).items():
                if method_name.startswith("_"):
                    continue
                if isinstance(method, (staticmethod, classmethod)):
                    method = method.__func__
                if inspect.isfunction(method):
                    yield f"{module.__name__}.{name}.{method_name}", method


def docstring_problems(module_names: Iterable[str]) -> list[str]:
    """Documented arguments that do not match the signature (see the module docstring)."""
    problems = []
    for module_name in module_names:
        module = importlib.import_module(module_name)
        for where, obj in _public_members(module):
            doc = obj.__doc__ if not inspect.isclass(obj) else obj.__doc__
            args = documented(doc)
            if args is not None:
                target = obj.__init__ if inspect.isclass(obj) else obj
                params = _parameters(target)
                if params is not None:
                    extra = [a for a in args if a not in params]
                    missing = [p for p in params if p not in args]
                    if extra:
                        problems.append(f"{where}: documents {extra}, not in its signature")
                    if missing:
                        problems.append(f"{where}: does not document {missing}")
            if inspect.isclass(obj) and dataclasses.is_dataclass(obj):
                attributes = documented(obj.__doc__, "Attributes")
                if attributes:
                    known = {f.name for f in dataclasses.fields(obj)} | set(dir(obj))
                    extra = [a for a in attributes if a not in known]
                    if extra:
                        problems.append(f"{where}: documents attributes {extra} it lacks")
    return problems


# ---------------------------------------------------------------------- __all__ and imports
def module_files(root: Path, packages: Iterable[str]) -> dict[str, Path]:
    """Module name -> file, for every module of ``packages`` under ``root``."""
    out = {}
    for package in packages:
        for path in sorted((root / package).rglob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


def _declared_all(tree: ast.Module) -> list[str] | None:
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(
            isinstance(t, ast.Name) and t.id == "__all__" for t in node.targets
        ):
            return [ast.literal_eval(e) for e in node.value.elts]  # type: ignore[attr-defined]
    return None


def _imports(tree: ast.Module, module_name: str, is_package: bool) -> Iterator[tuple[str, str]]:
    """(source module, name) of every ``from X import name`` (relative ones resolved)."""
    for node in ast.walk(tree):
        if not isinstance(node, ast.ImportFrom):
            continue
        if node.level:
            base = module_name.split(".")
            base = base if is_package else base[:-1]
            base = base[: len(base) - (node.level - 1)]
            source = ".".join(base + ([node.module] if node.module else []))
        else:
            source = node.module or ""
        for alias in node.names:
            yield source, alias.name


def _signature_names(tree: ast.Module, exported: set[str]) -> set[str]:
    """Names in the signatures (annotations, defaults) and bases of the exported functions and
    classes of a module, and of their public methods."""
    out: set[str] = set()

    def visit_function(node) -> None:
        parts = [node.returns, *node.args.defaults, *node.args.kw_defaults]
        args = [*node.args.posonlyargs, *node.args.args, *node.args.kwonlyargs]
        parts += [a.annotation for a in args]
        for part in parts:
            if part is not None:
                out.update(_names_in(part))

    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.name in exported:
            visit_function(node)
        elif isinstance(node, ast.ClassDef) and node.name in exported:
            for base in node.bases:
                out.update(_names_in(base))
            for item in node.body:
                if isinstance(item, (ast.FunctionDef, ast.AsyncFunctionDef)) and (
                    not item.name.startswith("_") or item.name == "__init__"
                ):
                    visit_function(item)
                elif isinstance(item, ast.AnnAssign):
                    out.update(_names_in(item.annotation))
    return out


def _names_in(node: ast.AST) -> set[str]:
    names = {n.id for n in ast.walk(node) if isinstance(n, ast.Name)}
    for n in ast.walk(node):  # string annotations (from __future__ import annotations)
        if isinstance(n, ast.Constant) and isinstance(n.value, str):
            names |= set(re.findall(r"[A-Za-z_]\w*", n.value))
    return names


def _dotted(node: ast.AST) -> str | None:
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        base = _dotted(node.value)
        return None if base is None else f"{base}.{node.attr}"
    return None


def all_problems(root: Path, packages: Iterable[str], users: Iterable[Path] = ()) -> list[str]:
    """``__all__`` that names what is not there, misses what others import from it, or exports
    what nothing else uses. ``users``: further files that may import (tests, benchmarks)."""
    modules = module_files(root, packages)
    trees = {name: ast.parse(path.read_text(encoding="utf-8")) for name, path in modules.items()}
    declared = {name: _declared_all(tree) for name, tree in trees.items()}
    problems = []
    for name, tree in trees.items():
        names = declared[name]
        if names is None:
            continue
        defined: set[str] = set()
        for node in tree.body:
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                defined.add(node.name)
            targets = node.targets if isinstance(node, ast.Assign) else (
                [node.target] if isinstance(node, ast.AnnAssign) else []
            )  # fmt: skip
            for target in targets:
                defined |= {n.id for n in ast.walk(target) if isinstance(n, ast.Name)}
        for node in ast.walk(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                defined |= {(a.asname or a.name).split(".")[0] for a in node.names}
        if "__getattr__" in defined:  # a module that imports its names lazily
            continue
        for missing in sorted(set(names) - defined):
            problems.append(f"{name}.__all__ lists {missing!r}, which it does not define")
    imported: dict[str, set[str]] = {}
    sources = dict(trees)
    for path in users:
        sources[f"<{path}>"] = ast.parse(path.read_text(encoding="utf-8"))
    for name, tree in sources.items():
        is_package = name in modules and modules[name].name == "__init__.py"
        submodules: dict[str, str] = {}  # local name -> module, for `module.attribute` uses
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                for alias in node.names:
                    if alias.name in modules:
                        submodules[alias.asname or alias.name] = alias.name
        for source, symbol in _imports(tree, name, is_package):
            if f"{source}.{symbol}" in modules:
                submodules[symbol] = f"{source}.{symbol}"
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute):
                dotted = _dotted(node.value)
                if dotted in submodules:
                    imported.setdefault(submodules[dotted], set()).add(node.attr)
        for source, symbol in _imports(tree, name, is_package):
            if source == name:
                continue
            imported.setdefault(source, set()).add(symbol)
            if source in declared and declared[source] is not None:
                if not symbol.startswith("_") and symbol not in declared[source]:
                    if f"{source}.{symbol}" not in modules:  # a submodule, not a name
                        problems.append(
                            f"{name} imports {symbol!r} from {source}, whose __all__ omits it"
                        )
    texts = "\n".join(p.read_text(encoding="utf-8") for p in users)
    api: set[tuple[str, str]] = set()  # (module, name) re-exported by a package's __all__
    for name, tree in trees.items():
        if modules[name].name == "__init__.py":
            for source, symbol in _imports(tree, name, True):
                if symbol in (declared[name] or ()):
                    api.add((source, symbol))
            for node in tree.body:  # names a package imports lazily: _LAZY = {name: module}
                if isinstance(node, ast.Assign) and any(
                    isinstance(t, ast.Name) and t.id == "_LAZY" for t in node.targets
                ):
                    for symbol, module in ast.literal_eval(node.value).items():
                        api.add((f"{name}.{module}", symbol))
    for name, names in declared.items():
        if modules[name].name == "__init__.py":
            continue  # the public API
        in_signatures = _signature_names(trees[name], set(names or ()))
        for symbol in names or ():
            if symbol in imported.get(name, set()) or (name, symbol) in api:
                continue
            if symbol in in_signatures:
                continue
            if re.search(rf"\b{re.escape(symbol)}\b", texts):
                continue  # mentioned by a notebook, the README, a test's attribute access
            problems.append(f"{name} exports {symbol!r}, which nothing else imports or uses")
    return problems


def import_root(root: Path) -> None:
    """Put ``root`` first on ``sys.path`` (for checking a fixture package)."""
    if str(root) not in sys.path:
        sys.path.insert(0, str(root))
