"""trajectories/ is a strict stack: no import cycle among its modules, counting imports made
inside functions, and none of them imports htetran_opt."""

import ast
from pathlib import Path

import trajectories

ROOT = Path(trajectories.__file__).parent


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _imports(path: Path) -> list[tuple[str, bool]]:
    """(imported module, made inside a function) for every import of the file."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    nested: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            for sub in ast.walk(node):
                if isinstance(sub, ast.Import | ast.ImportFrom):
                    nested.add(id(sub))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, id(node) in nested) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.append((node.module, id(node) in nested))
    return out


def _graph() -> dict[str, set[str]]:
    files = sorted(ROOT.rglob("*.py"))
    names = {_module_name(f) for f in files}
    graph: dict[str, set[str]] = {}
    for f in files:
        me = _module_name(f)
        deps = set()
        for mod, _ in _imports(f):
            # "from trajectories.export import x" names a package; the package itself is a node
            while mod and mod not in names:
                mod = mod.rpartition(".")[0]
            if mod and mod != me and not me.startswith(mod + "."):
                deps.add(mod)
        graph[me] = deps
    return graph


def _find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(n: str) -> list[str] | None:
        state[n] = 1
        stack.append(n)
        for m in sorted(graph.get(n, ())):
            if state.get(m) == 1:
                return stack[stack.index(m) :] + [m]
            if m not in state:
                found = visit(m)
                if found:
                    return found
        stack.pop()
        state[n] = 2
        return None

    for n in sorted(graph):
        if n not in state:
            found = visit(n)
            if found:
                return found
    return None


def test_cycle_finder_finds_a_cycle():
    assert _find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _find_cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None


def test_no_import_cycle_in_trajectories():
    graph = _graph()
    assert "trajectories.trajectory" in graph and "trajectories.ocp" in graph
    assert _find_cycle(graph) is None


def test_no_function_level_import_of_package_modules_outside_export():
    # export/ loads its writers (and rosbags) on demand; the core stack imports at the top
    offenders = []
    for f in sorted(ROOT.glob("*.py")):
        for mod, nested in _imports(f):
            if nested and mod.split(".")[0] == "trajectories":
                offenders.append(f"{f.name}: {mod}")
    assert offenders == []


def test_trajectories_never_imports_htetran_opt():
    for f in sorted(ROOT.rglob("*.py")):
        for mod, _ in _imports(f):
            assert mod.split(".")[0] != "htetran_opt", f"{f}: imports {mod}"
