"""The house in layers, read from the code's own imports.

Every import of ``src/motoride`` and of ``derivation/`` (``motoride.derivation``) is read
with :mod:`ast` (function-local ones and those under ``TYPE_CHECKING`` too: a cycle that
only a lazy import closes is still a cycle), except the lazy face of the root package,
whose names load on first use.
"""

from __future__ import annotations

import ast
import functools
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SOURCE = ROOT / "src"
FOLDERS = (("motoride", SOURCE / "motoride"), ("motoride.derivation", ROOT / "derivation"))
"""Each package read and its folder: the runtime, and the derivation on top of it."""

LAYERS = (
    (
        "motoride",
        "motoride.errors",
        "motoride.budget",
        "motoride.files",
        "motoride.generated",
        "motoride.progress",
        "motoride.threads",
    ),
    ("motoride.models",),
    ("motoride.solve",),
    ("motoride.roads", "motoride.comfort"),
    ("motoride.simulation",),
    ("motoride.spectral",),
    ("motoride.study",),
    ("motoride.design",),
    ("motoride.plots",),
    ("motoride.paper",),
    ("motoride.export",),
    ("motoride.cli", "motoride.__main__"),
    ("motoride.derivation",),
)
"""The rooms from the bottom up: a module imports its own room and the rooms below."""


def _modules() -> dict[str, Path]:
    found = {}
    for package, folder in FOLDERS:
        for path in sorted(folder.rglob("*.py")):
            parts = [package, *path.relative_to(folder).with_suffix("").parts]
            if parts[-1] == "__init__":
                parts = parts[:-1]
            found[".".join(parts)] = path
    return found


MODULES = _modules()
RUNTIME = [m for m in MODULES if not m.startswith("motoride.derivation")]


def _owner(name: str) -> str | None:
    """The module of ``MODULES`` an imported name lives in (a module, or a name in one)."""
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name or None


def _package(module: str) -> str:
    path = MODULES[module]
    return module if path.name == "__init__.py" else module.rpartition(".")[0]


@functools.cache
def _tree(module: str) -> ast.Module:
    path = MODULES[module]
    return ast.parse(path.read_text(), str(path))


@functools.cache
def _imports(module: str) -> list[tuple[str, str | None, int]]:
    """(imported module or name, the name if ``from ... import name``, line) of ``module``."""
    tree = _tree(module)
    nodes = ast.walk(tree)
    if module == "motoride":  # the lazy face: only what it imports on import
        nodes = iter(tree.body)
    base = _package(module)
    out = []
    for node in nodes:
        if isinstance(node, ast.Import):
            out += [(alias.name, None, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            origin = base
            for _ in range(max(node.level - 1, 0)):
                origin = origin.rpartition(".")[0]
            source = (
                (f"{origin}.{node.module}" if node.module else origin)
                if node.level
                else (node.module or "")
            )
            out.append((source, None, node.lineno))
            out += [(f"{source}.{a.name}", a.name, node.lineno) for a in node.names]
    return [item for item in out if item[0].split(".")[0] == "motoride"]


def _graph() -> dict[str, set[str]]:
    edges: dict[str, set[str]] = {m: set() for m in MODULES}
    for module in MODULES:
        for name, _, _ in _imports(module):
            target = _owner(name)
            if target and target != module:
                edges[module].add(target)
    return edges


def _cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(node: str) -> None:
        index[node] = low[node] = counter[0]
        counter[0] += 1
        stack.append(node)
        on.add(node)
        for other in sorted(edges[node]):
            if other not in index:
                visit(other)
                low[node] = min(low[node], low[other])
            elif other in on:
                low[node] = min(low[node], index[other])
        if low[node] == index[node]:
            component = []
            while True:
                top = stack.pop()
                on.discard(top)
                component.append(top)
                if top == node:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for node in sorted(edges):
        if node not in index:
            visit(node)
    return out


def _layer(module: str) -> int:
    for rank, rooms in enumerate(LAYERS):
        for room in rooms:
            if module == room or (room != "motoride" and module.startswith(room + ".")):
                return rank
    raise AssertionError(f"{module} is in no room of LAYERS")


def test_the_graph_is_read():
    """The reading sees the imports it must (a test of the test)."""
    edges = _graph()
    assert "motoride.simulation.drive" in edges["motoride.cli.ride"] or any(
        e.startswith("motoride.simulation") for e in edges["motoride.cli.ride"]
    )
    assert "motoride.models.linear" in edges["motoride.simulation.drive"]
    # derivation/ too, its lazy (function-local) imports included.
    assert "motoride.derivation.nonlinear_scalar" in edges["motoride.derivation.nonlinear"]
    assert "motoride.derivation.emit" in edges["motoride.derivation.targets.base"]
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_import_cycle():
    cycles = _cycles(_graph())
    assert not cycles, "\n".join(" -> ".join(c) for c in cycles)


def test_each_room_imports_only_itself_and_the_rooms_below():
    wrong = []
    for module, targets in _graph().items():
        for target in targets:
            if _layer(target) > _layer(module):
                wrong.append(f"{module} imports {target}")
    assert not wrong, "\n".join(sorted(wrong))


def test_no_private_name_crosses_a_package():
    crossing = []
    for module in MODULES:
        for name, imported, line in _imports(module):
            if imported is None or not imported.startswith("_") or imported.startswith("__"):
                continue
            source = _owner(name.rpartition(".")[0])
            if source is not None and _package(source) != _package(module):
                crossing.append(f"{MODULES[module].relative_to(ROOT)}:{line} imports {name}")
    assert not crossing, "\n".join(crossing)


@pytest.mark.parametrize("folder", ["src/motoride", "derivation", "tests", "benchmarks"])
def test_no_module_over_600_lines(folder):
    long = []
    for path in sorted((ROOT / folder).rglob("*.py")):
        count = len(path.read_text().splitlines())
        if count > 600:
            long.append(f"{path.relative_to(ROOT)}: {count} lines")
    assert not long, "\n".join(long)


def test_at_most_ten_modules_on_the_top_floor():
    top = sorted(p.name for p in (SOURCE / "motoride").glob("*.py"))
    assert len(top) <= 10, top


def test_the_runtime_never_imports_the_derivation_or_sympy():
    offenders = [
        f"{module} imports {name}"
        for module in RUNTIME
        for name, _, _ in _imports(module)
        if name.startswith("motoride.derivation")
    ]
    for module in RUNTIME:
        for node in ast.walk(_tree(module)):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and not node.level:
                names = [node.module or ""]
            offenders += [f"{module} imports {n}" for n in names if n.split(".")[0] == "sympy"]
    # The derive command starts the code generation in a child process, by name only.
    assert not offenders, "\n".join(offenders)
