"""The package's import structure: no import cycle, and imports only run downwards.

The layer order (lowest first) is written down here and in the README's layout
section. A module may import from its own subpackage or from a lower layer,
never from its own layer's other subpackages or from a higher one. Every import
counts: module-level, inside functions (a lazy import does not hide an edge) and
under ``TYPE_CHECKING``.
"""

from __future__ import annotations

import ast
from collections import defaultdict
from pathlib import Path

import pytest

import pinflex

LAYERS: tuple[tuple[str, ...], ...] = (
    ("exceptions", "_version"),
    ("_checks", "_tables", "_rk4", "_buffered", "_display", "fileio", "resources"),
    ("params", "plotting", "results"),
    ("params_rotary",),
    ("robot_file",),
    ("rigid", "linear", "robot_keys"),
    ("flexible", "servo"),
    ("delta", "rotary"),
    ("coupled", "calibration", "visual", "robots"),
    ("motion", "sweep"),
    ("tuning",),
    ("report",),
    ("cli",),
    ("__init__", "__main__"),
)
"""Components of ``pinflex`` by layer, lowest first (``__init__``: the public face)."""

PACKAGE = Path(pinflex.__file__).parent


def modules(root: Path = PACKAGE) -> dict[str, Path]:
    """Every module of the package by dotted name."""
    out = {}
    for path in root.rglob("*.py"):
        parts = list(path.relative_to(root.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def import_graph(mods: dict[str, Path]) -> dict[str, set[str]]:
    """Module -> the package modules it imports (anywhere in its body)."""
    graph: dict[str, set[str]] = defaultdict(set)
    for name, path in mods.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    keep = package.split(".")[: len(package.split(".")) - node.level + 1]
                    base = ".".join(keep + ([base] if base else []))
                targets = [base, *(f"{base}.{a.name}" for a in node.names)]
            else:
                continue
            graph[name].update(t for t in targets if t in mods and t != name)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def component(module: str) -> str:
    """``pinflex.coupled.system`` -> ``coupled``; ``pinflex`` -> ``__init__``."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def layer_violations(graph: dict[str, set[str]]) -> list[str]:
    """Each import that runs sideways or upwards, as ``a -> b (layer i -> j)``."""
    level = {c: i for i, layer in enumerate(LAYERS) for c in layer}
    bad = []
    for a, targets in sorted(graph.items()):
        for b in sorted(targets):
            ca, cb = component(a), component(b)
            if ca == cb:
                continue
            if ca not in level or cb not in level:
                bad.append(f"{a} -> {b}: component not in LAYERS")
            elif level[cb] >= level[ca]:
                bad.append(f"{a} -> {b} (layer {level[ca]} -> {level[cb]})")
    return bad


GRAPH = import_graph(modules())


def test_every_component_has_a_layer():
    """Every package component is listed in a layer."""
    listed = {c for layer in LAYERS for c in layer}
    assert {component(m) for m in modules()} <= listed


def test_no_import_cycle():
    """The package's import graph has no cycle."""
    assert cycles(GRAPH) == []


def test_imports_run_downwards():
    """Every import goes to the same or a lower layer."""
    assert layer_violations(GRAPH) == []


@pytest.mark.parametrize("extra", [("pinflex.params", "pinflex.coupled.system")])
def test_the_checks_see_a_planted_cycle_and_an_upward_import(extra):
    """A planted back edge is found as both a cycle and an upward import."""
    graph = {k: set(v) for k, v in GRAPH.items()}
    graph.setdefault(extra[0], set()).add(extra[1])
    assert any(extra[0] in c and extra[1] in c for c in cycles(graph))
    assert any(v.startswith(f"{extra[0]} -> {extra[1]}") for v in layer_violations(graph))


def test_relative_imports_resolve(tmp_path):
    """Relative imports, at module level and in functions, resolve to their modules."""
    pkg = tmp_path / "pinflex"
    (pkg / "a").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "a" / "__init__.py").write_text("")
    (pkg / "a" / "x.py").write_text("from ..b import y\n")
    (pkg / "b.py").write_text("def f():\n    from .a import x\n")
    graph = import_graph(modules(pkg))
    assert cycles(graph) == [["pinflex.a.x", "pinflex.b"]]


KIND_FREE = ("coupled", "linear", "sweep", "tuning")
"""Components that work on any robot: they may import no robot kind."""

ROBOT_KINDS = ("delta", "rotary", "robots")
"""The components that know a robot kind (and the one that knows them all)."""


def test_generic_components_import_no_robot_kind():
    """Robot-generic components import no robot-kind package."""
    bad = [f"{a} -> {b}" for a, targets in sorted(GRAPH.items()) for b in sorted(targets)
           if component(a) in KIND_FREE and component(b) in ROBOT_KINDS]
    assert bad == []
