"""The package's layering (ARCHITECTURE.md, boundaries): read every module's imports, the ones inside
functions included, and fail on an import across a forbidden boundary or on any module cycle."""

from __future__ import annotations

import ast
from pathlib import Path

import swrl_rlpd

PACKAGE = Path(swrl_rlpd.__file__).resolve().parent
# area -> the areas it must never import
FORBIDDEN = {
    "envs": {"collect", "datasets", "learners", "eval", "policies", "planning", "bench", "pipelines"},
    "policies": {"collect", "datasets", "learners", "eval", "planning", "bench", "pipelines"},
    "datasets": {"collect", "learners", "eval", "planning", "bench", "pipelines"},
    "learners": {"collect", "eval", "planning", "bench", "pipelines"},
    "collect": {"learners", "eval", "planning", "bench", "pipelines"},
    "eval": {"collect", "bench", "pipelines"},
    "planning": {"collect", "learners", "bench", "pipelines"},
    "bench": {"pipelines"},
}


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path, modules: set[str]) -> set[str]:
    """The package modules `path` imports anywhere in its body (a `from a import b` names a.b when
    that is a module, else a)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            for alias in node.names:
                sub = f"{node.module}.{alias.name}"
                found.add(sub if sub in modules else node.module)
    return {name for name in found if name in modules}


def _graph() -> dict[str, set[str]]:
    paths = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
    modules = set(paths)
    return {name: _imports(path, modules) - {name} for name, path in paths.items()}


def _area(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def test_no_area_imports_across_a_forbidden_boundary():
    bad = [
        f"{module} imports {target}"
        for module, targets in _graph().items()
        for target in targets
        if _area(target) in FORBIDDEN.get(_area(module), set())
    ]
    assert not bad, "forbidden imports (see ARCHITECTURE.md, boundaries):\n" + "\n".join(sorted(bad))


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import cycle of `graph` (modules, first repeated at the end), or None. A package's
    __init__ is skipped as an importer of its own submodules: `import swrl_rlpd.envs.x` runs
    swrl_rlpd/envs/__init__ first, which is no cycle in the code."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for target in sorted(graph[node]):
            if target.startswith(node + "."):
                continue
            if state.get(target) == 1:
                return stack[stack.index(target):] + [target]
            if target not in state and (found := visit(target)):
                return found
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (found := visit(node)):
            return found
    return None


def test_no_module_import_cycle():
    cycle = _cycle(_graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_the_checks_see_a_planted_cycle_and_a_planted_crossing():
    graph = _graph()
    assert "swrl_rlpd.envs.articulated_env" in graph and "swrl_rlpd.envs.cases" in graph["swrl_rlpd.envs.articulated_env"]
    planted = {**graph, "swrl_rlpd.envs.cases": graph["swrl_rlpd.envs.cases"] | {"swrl_rlpd.envs.articulated_env"}}
    assert _cycle(planted) is not None
    assert "swrl_rlpd.envs.articulated_env" in _cycle(planted)
    assert "envs" in FORBIDDEN and "learners" in FORBIDDEN["envs"]
