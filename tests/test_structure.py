"""The package's shape: imports run one way (no cycle in src/), nothing below the top layer knows the paper,
and a module imports another of dynval inside a function only with a comment saying why.

The expected values come from reading the source files with ``ast`` (no module is imported here).
"""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "dynval"
#: The top layer: the package's API, the command line, sweeps, benchmarks, and the paper's case itself.
TOP = ("dynval", "dynval.cli", "dynval.sweep", "dynval.bench", "dynval.paper", "dynval.__main__")


def _modules() -> dict[str, Path]:
    out = {}
    for path in SRC.rglob("*.py"):
        parts = path.relative_to(SRC.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


MODULES = _modules()


def _target(module: str, node: ast.ImportFrom, alias: str) -> str | None:
    """The dynval module an ``from X import alias`` names (a submodule if alias is one), or None."""
    if node.level:
        package = module if MODULES[module].name == "__init__.py" else module.rpartition(".")[0]
        for _ in range(node.level - 1):
            package = package.rpartition(".")[0]
        base = package + (f".{node.module}" if node.module else "")
    else:
        base = node.module or ""
    if not base.startswith("dynval"):
        return None
    name = f"{base}.{alias}"
    while name not in MODULES and "." in name:
        name = name.rpartition(".")[0]
    return name if name in MODULES else None


def _imports() -> list[tuple[str, str, bool, int, str]]:
    """(importer, imported, at module level, line, the line's text and the one before it) for every import
    of a dynval module in src/."""
    out = []
    for module, path in MODULES.items():
        lines = path.read_text(encoding="utf-8").splitlines()
        tree = ast.parse("\n".join(lines))
        top = {id(n) for n in tree.body} | {id(n) for t in tree.body if isinstance(t, ast.If) for n in t.body}
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                targets = [_target(module, node, a.name) for a in node.names]
            elif isinstance(node, ast.Import):
                targets = [a.name if a.name in MODULES else None for a in node.names]
            else:
                continue
            context = lines[node.lineno - 1] + "\n" + (lines[node.lineno - 2] if node.lineno > 1 else "")
            for t in targets:
                if t is not None and t != module:
                    out.append((module, t, id(node) in top, node.lineno, context))
    return out


IMPORTS = _imports()


def _cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(edges.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            part = []
            while True:
                w = stack.pop()
                on.discard(w)
                part.append(w)
                if w == v:
                    break
            if len(part) > 1:
                found.append(sorted(part))

    for v in sorted(MODULES):
        if v not in index:
            visit(v)
    return found


def test_the_walk_sees_the_package():
    assert len(MODULES) > 60 and "dynval.study" in MODULES and "dynval.references.lagrange.model" in MODULES
    assert any(a == "dynval.study" and b == "dynval.metrics" for a, b, *_ in IMPORTS)


def test_no_import_cycle_in_src():
    edges: dict[str, set[str]] = {}
    for a, b, *_ in IMPORTS:
        edges.setdefault(a, set()).add(b)
    assert _cycles(edges) == []


def test_only_the_top_layer_imports_the_paper():
    below = sorted({(a, line) for a, b, _, line, _ in IMPORTS
                    if b.startswith("dynval.paper") and not any(a == t or a.startswith(t + ".") for t in TOP)})
    assert below == []


def test_an_import_inside_a_function_says_why():
    """Module level unless an optional dependency or start-up time needs it: then a comment says which."""
    silent = sorted(f"{a}:{line}" for a, b, top, line, context in IMPORTS if not top and "#" not in context)
    assert silent == []
