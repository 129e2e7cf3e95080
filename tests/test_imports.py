"""The package's import graph: one direction of flow, no cycles.

Read from the source with `ast` (every import statement, in functions too; those under
`if TYPE_CHECKING:` are type hints only and never run). `floatgs.ui` talks to vehicles through
`floatgs.vehicle`; only its command module, where the vehicles are made, imports the simulation.
"""

from __future__ import annotations

import ast
from pathlib import Path

import floatgs

PACKAGE = Path(floatgs.__file__).resolve().parent
COMPOSITION_ROOT = "floatgs.ui.commands"  # builds the ground station's vehicles


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _type_checking_only(node: ast.AST) -> bool:
    return isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test)


def _imports(tree: ast.AST, here: str, is_package: bool) -> set[str]:
    found: set[str] = set()

    def visit(node: ast.AST) -> None:
        if _type_checking_only(node):
            return
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = here.split(".")
                base = base[: len(base) - node.level + (1 if is_package else 0)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            found.add(mod)
            found.update(f"{mod}.{a.name}" for a in node.names)  # `from pkg import module`
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    return found


def import_graph() -> dict[str, set[str]]:
    files = {_module_name(f): f for f in PACKAGE.rglob("*.py")}
    graph = {}
    for name, path in files.items():
        targets = _imports(ast.parse(path.read_text()), name, path.name == "__init__.py")
        graph[name] = {t for t in targets if t in files and t != name}
    return graph


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def dfs(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                return stack[stack.index(nxt):] + [nxt]
            if nxt not in state and (found := dfs(nxt)):
                return found
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (found := dfs(node)):
            return found
    return None


def test_the_graph_sees_imports_inside_functions_and_skips_type_hints():
    graph = import_graph()
    assert "floatgs.sim.vehicle" in graph["floatgs.ui.commands"]  # imported inside a function
    assert "floatgs.ui.app" not in graph["floatgs.ui.panels"]  # under TYPE_CHECKING only
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]


def test_the_package_has_no_import_cycle():
    assert _cycle(import_graph()) is None


def test_the_ui_never_imports_the_simulation_the_link_or_pybullet():
    graph = import_graph()
    for name, targets in graph.items():
        if not name.startswith("floatgs.ui") or name == COMPOSITION_ROOT:
            continue
        bad = sorted(t for t in targets if t.startswith(("floatgs.sim", "floatgs.link")))
        assert not bad, f"{name} imports {bad}"
    for path in (PACKAGE / "ui").rglob("*.py"):
        if _module_name(path) == COMPOSITION_ROOT:
            continue
        mods = _imports(ast.parse(path.read_text()), _module_name(path), path.name == "__init__.py")
        assert not any(m == "pybullet" or m.startswith("pybullet.") for m in mods), path.name


def test_the_simulation_never_imports_the_experiments_or_the_ui():
    graph = import_graph()
    for name, targets in graph.items():
        if name.startswith("floatgs.sim"):
            bad = sorted(t for t in targets if t.startswith(("floatgs.experiments", "floatgs.ui")))
            assert not bad, f"{name} imports {bad}"


def test_every_scene_kinds_metrics_lives_outside_the_experiments_and_the_ui():
    """The live scene mission (`floatgs.sim.scene_run`) resolves the kind's `metrics` name at run time:
    a name in `floatgs.experiments` or `floatgs.ui` would have the simulation call into them."""
    from floatgs.scene_kinds import KINDS
    from floatgs.scene_parts import resolve

    named = {name: kind.metrics for name, kind in KINDS.items() if kind.metrics}
    assert named, "no scene kind names a metrics function"
    for name, path in named.items():
        module = path.partition(":")[0]
        assert not module.startswith(("floatgs.experiments", "floatgs.ui")), f"scene kind {name!r}: metrics={path!r}"
        assert callable(resolve(path)), f"scene kind {name!r}: metrics={path!r} does not resolve to a function"
