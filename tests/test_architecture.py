"""Architecture rules, read from the source of every module of both packages (recursively).

- ``planner`` is onboard code: it never imports the simulator (``auvsim``), MuJoCo or dm_control;
- no import cycle between modules, lazy (function-level) imports included;
- no private name (``_x``) imported or reached across modules;
- no module over 600 lines; no function over 80 lines in the rooms that hold the loop and the
  search (``auvsim/mission``, ``planner/search``);
- every package ``__init__`` says what lives there (a docstring).
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("planner", "auvsim")


def _modules() -> dict[str, Path]:
    """Dotted module name -> file, for every .py file of both packages."""
    out: dict[str, Path] = {}
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            if "conf" in path.relative_to(ROOT).parts:
                continue
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = path
    return out


MODULES = _modules()


def _resolve(name: str) -> str | None:
    """The internal module a dotted import name refers to (the longest known prefix)."""
    parts = name.split(".")
    while parts:
        cand = ".".join(parts)
        if cand in MODULES:
            return cand
        parts.pop()
    return None


def _imports(module: str) -> list[tuple[str, list[str], int]]:
    """(target module, names imported from it, line) for every import in the module, nested
    ones (inside functions) included."""
    tree = ast.parse(MODULES[module].read_text())
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                target = _resolve(alias.name)
                if target:
                    out.append((target, [], node.lineno))
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            base = node.module
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                if sub in MODULES:  # ``from pkg import module``: an edge to the module
                    out.append((sub, [], node.lineno))
                else:
                    target = _resolve(base)
                    if target:
                        out.append((target, [alias.name], node.lineno))
    return out


def test_the_walk_sees_every_room():
    rooms = {m.split(".")[1] for m in MODULES if m.count(".") >= 1}
    for room in ("currents", "chart", "tracking", "forecast", "path", "search", "optimal"):
        assert room in rooms
    for room in ("config", "world", "vehicle", "onboard", "mission", "recording", "experiment"):
        assert room in rooms
    assert len(MODULES) > 100


def test_planner_never_imports_mujoco_or_auvsim():
    planner_modules = sorted(m for m in MODULES if m.split(".")[0] == "planner")
    code = (
        "import sys\n"
        f"for m in {planner_modules!r}:\n"
        "    __import__(m)\n"
        "bad = sorted(k for k in sys.modules if k.split('.')[0] in ('mujoco', 'auvsim', 'dm_control'))\n"
        "print(','.join(bad))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", f"planner pulled in: {out.stdout.strip()}"
    # And not even lazily: no import statement anywhere in planner names them.
    for m in planner_modules:
        for node in ast.walk(ast.parse(MODULES[m].read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            for n in names:
                assert n.split(".")[0] not in ("mujoco", "auvsim", "dm_control"), (m, n)


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    found: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    sys.setrecursionlimit(10000)
    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_no_import_cycles_lazy_imports_included():
    graph = {m: {t for t, _, _ in _imports(m) if t != m} for m in MODULES}
    # A package's __init__ is loaded before any of its submodules; an edge from a submodule to
    # its own package's __init__ is only a cycle when that __init__ imports back, which the
    # graph sees as an ordinary edge.
    assert _cycles(graph) == []


def test_no_private_names_across_modules():
    bad = []
    for m in MODULES:
        tree = ast.parse(MODULES[m].read_text())
        aliases: dict[str, str] = {}
        for target, names, line in _imports(m):
            for n in names:
                if n.startswith("_") and not n.startswith("__"):
                    bad.append(f"{m}:{line} imports {target}.{n}")
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                for a in node.names:
                    if _resolve(a.name) == a.name:
                        aliases[a.asname or a.name] = a.name
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                for a in node.names:
                    sub = f"{node.module}.{a.name}"
                    if sub in MODULES:
                        aliases[a.asname or a.name] = sub
        for node in ast.walk(tree):
            if (
                isinstance(node, ast.Attribute)
                and isinstance(node.value, ast.Name)
                and node.value.id in aliases
                and node.attr.startswith("_")
                and not node.attr.startswith("__")
            ):
                bad.append(f"{m}:{node.lineno} reaches {aliases[node.value.id]}.{node.attr}")
    assert bad == []


def test_no_module_over_600_lines():
    long = {m: n for m, p in MODULES.items() if (n := len(p.read_text().splitlines())) > 600}
    assert long == {}


@pytest.mark.parametrize("room", ["auvsim.mission", "planner.search"])
def test_no_function_over_80_lines_in_the_loop_and_the_search(room):
    long = []
    for m, path in MODULES.items():
        if not (m == room or m.startswith(room + ".")):
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = node.end_lineno - node.lineno + 1
                if n > 80:
                    long.append(f"{m}.{node.name}: {n} lines")
    assert long == []


def test_every_package_says_what_lives_there():
    for m, path in MODULES.items():
        if path.name == "__init__.py":
            doc = ast.get_docstring(ast.parse(path.read_text()))
            assert doc and len(doc) > 40 and "TODO" not in doc, m


def test_the_protocol_module_imports_nothing_heavy():
    # A user's planner that only wants the protocols must not load DE, the lattice or numba.
    code = (
        "import sys, planner.interfaces\n"
        "print(','.join(sorted(k for k in sys.modules if k.startswith(('planner.', 'numba', 'scipy')) and k != 'planner.interfaces')))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_no_cache_is_keyed_on_an_object_id():
    # id() of a dead object is recycled: a cache keyed on it can serve another chart's edges.
    # A function that both calls id() and touches a module-level cache is flagged (id() as a
    # within-call identity map, e.g. matching survivors to their old index, is fine).
    bad = []
    for m, path in MODULES.items():
        tree = ast.parse(path.read_text())
        caches = {
            t.id
            for node in tree.body
            if isinstance(node, (ast.Assign, ast.AnnAssign))
            for t in (node.targets if isinstance(node, ast.Assign) else [node.target])
            if isinstance(t, ast.Name) and "CACHE" in t.id.upper()
        }
        for fn in ast.walk(tree):
            if not isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            names = {n.id for n in ast.walk(fn) if isinstance(n, ast.Name)}
            calls_id = any(
                isinstance(n, ast.Call) and isinstance(n.func, ast.Name) and n.func.id == "id"
                for n in ast.walk(fn)
            )
            if calls_id and (names & caches or "cache" in fn.name.lower()):
                bad.append(f"{m}.{fn.name}")
    assert bad == []
