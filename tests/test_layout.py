"""The house rules of DESIGN §2, checked on the source: no import cycle among the project's
modules (function-level imports included), and ``solvers`` / ``trajectories`` never import
``htetran_opt``."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("htetran_opt", "solvers", "trajectories")


def _modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for path in (ROOT / pkg).rglob("*.py"):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


def _imports(name: str, path: Path, known: set[str]) -> set[str]:
    """Project modules that ``name`` imports anywhere in its source (``TYPE_CHECKING`` blocks
    excepted: they never run)."""
    tree = ast.parse(path.read_text(), str(path))
    is_pkg = path.name == "__init__.py"
    skip: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            skip |= {id(n) for n in ast.walk(node)}
    found = set()
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        targets = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".") if is_pkg else name.split(".")[:-1]
                base = base[:len(base) - (node.level - 1)] if node.level > 1 else base
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            targets = [mod] + [f"{mod}.{a.name}" for a in node.names]
        for t in targets:
            # the deepest project module named (a package import also runs its __init__)
            while t and t not in known:
                t = t.rpartition(".")[0]
            if t and t != name:
                found.add(t)
    return found


def _graph() -> dict[str, set[str]]:
    mods = _modules()
    known = set(mods)
    graph = {}
    for name, path in mods.items():
        deps = _imports(name, path, known)
        # importing a.b.c runs a/__init__ and a.b/__init__ first
        for d in list(deps):
            parts = d.split(".")
            parents = {".".join(parts[:i]) for i in range(1, len(parts))}
            deps |= parents & known
        deps.discard(name)
        # a package's own __init__ is run before its submodules: not a dependency edge back
        graph[name] = {d for d in deps if not name.startswith(d + ".")}
    return graph


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(n: str) -> list[str] | None:
        state[n] = 1
        stack.append(n)
        for m in sorted(graph.get(n, ())):
            if state.get(m) == 1:
                return stack[stack.index(m):] + [m]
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


def test_the_checker_finds_a_planted_cycle():
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set()}) is None


def test_no_import_cycle_among_project_modules():
    cycle = _cycle(_graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


@pytest.mark.parametrize("pkg", ["solvers", "trajectories"])
def test_lower_layers_never_import_the_domain(pkg):
    bad = {name: sorted(d for d in deps if d.startswith("htetran_opt"))
           for name, deps in _graph().items() if name.split(".")[0] == pkg}
    assert not {k: v for k, v in bad.items() if v}


def test_trajectories_core_imports_its_modules_at_the_top():
    # export/ loads its writers (and rosbags) on demand; the core stack imports at the top,
    # so the order of the stack is visible in every module's header
    offenders = []
    for path in sorted((ROOT / "trajectories").glob("*.py")):
        tree = ast.parse(path.read_text())
        for fn in ast.walk(tree):
            if not isinstance(fn, ast.FunctionDef | ast.AsyncFunctionDef):
                continue
            for node in ast.walk(fn):
                mod = (node.module if isinstance(node, ast.ImportFrom) and not node.level
                       else "trajectories" if isinstance(node, ast.ImportFrom) else None)
                if isinstance(node, ast.Import):
                    mod = node.names[0].name
                if mod and mod.split(".")[0] == "trajectories":
                    offenders.append(f"{path.name}: {mod}")
    assert offenders == []
