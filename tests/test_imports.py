"""The import graph of src/precrash: no cycle, and no import against the layer order of
docs/architecture.md. Every import statement counts, also those inside functions."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "precrash"

#: The layers, bottom first (docs/architecture.md); a module may import its own layer and those below.
LAYERS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("base", ("precrash.errors", "precrash.vocabulary", "precrash.version", "precrash.schema",
              "precrash.geometry", "precrash.progress", "precrash.parallel", "precrash.figure_files", "precrash.agg_text", "precrash._version", "precrash.files",
              "precrash.limits", "precrash.printable")),
    ("cases", ("precrash.cases",)),
    ("systems", ("precrash.systems",)),
    ("engine", ("precrash.engine",)),
    ("analysis", ("precrash.analysis", "precrash.injury")),
    ("simulation", ("precrash.simulation",)),
    ("synthetic", ("precrash.cases.synthetic",)),
    ("study", ("precrash.study",)),
    ("report", ("precrash.report",)),
    ("api", ("precrash.results", "precrash.cli", "precrash")),
)


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


MODULES = {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def layer_of(module: str) -> int:
    """Index of the layer of a module: the longest matching prefix wins (cases.synthetic over cases)."""
    best, length = None, -1
    for index, (_, prefixes) in enumerate(LAYERS):
        for prefix in prefixes:
            if (module == prefix or module.startswith(prefix + ".")) and len(prefix) > length:
                best, length = index, len(prefix)
    assert best is not None, f"{module} is in no layer of docs/architecture.md"
    return best


def imports_of(module: str) -> set[str]:
    """The precrash modules that ``module`` imports (resolved to modules that exist)."""
    path = MODULES[module]
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    found: set[str] = set()

    def add(name: str) -> None:
        while name and name not in MODULES:  # precrash.x.y.Name -> precrash.x.y
            name = name.rsplit(".", 1)[0] if "." in name else ""
        if name and name != module:
            found.add(name)

    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("precrash"):
                    add(alias.name)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            elif node.module and node.module.startswith("precrash"):
                target = node.module
            else:
                continue
            for alias in node.names:  # ``from . import x`` imports the module x
                candidate = f"{target}.{alias.name}"
                add(candidate if candidate in MODULES else target)
    return found


GRAPH = {module: imports_of(module) for module in MODULES}


def test_every_module_has_a_layer():
    for module in MODULES:
        layer_of(module)


def test_no_import_goes_up_the_layers():
    against = sorted(
        f"{module} ({LAYERS[layer_of(module)][0]}) imports {target} ({LAYERS[layer_of(target)][0]})"
        for module, targets in GRAPH.items() for target in targets if layer_of(target) > layer_of(module)
    )
    assert against == []


def test_the_import_graph_has_no_cycle():
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(module: str) -> None:
        state[module] = 1
        path.append(module)
        for target in sorted(GRAPH[module]):
            if state.get(target) == 1:
                cycle = path[path.index(target):] + [target]
                pytest.fail("import cycle: " + " -> ".join(cycle))
            if target not in state:
                visit(target)
        path.pop()
        state[module] = 2

    for module in sorted(GRAPH):
        if module not in state:
            visit(module)


def test_the_checker_sees_relative_and_lazy_imports():
    # the test would pass vacuously if it resolved nothing: known edges must be there
    assert "precrash.systems.components" in GRAPH["precrash.systems.brakes"]
    assert "precrash.report.writer" in GRAPH["precrash.results"]  # imported inside a method
    assert "precrash.study.runner" in GRAPH["precrash.results"]


def test_the_layers_are_those_of_the_architecture_document():
    text = (PACKAGE.parents[1] / "docs" / "architecture.md").read_text(encoding="utf-8")
    for name, prefixes in LAYERS:
        assert f"**{name}**" in text, name
        for prefix in prefixes:
            assert f"`{prefix}`" in text, prefix
