"""Checks of the tree's structure anyone can run: no import cycle in ``armpose``, small
modules, no repeated blocks of code in ``server/``, one ray–sphere implementation, and the
library (everything but the command line) independent of the client and of files
outside the package."""

from __future__ import annotations

import ast
import hashlib
import re
from collections import defaultdict
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SERVER = REPO / "server"
PACKAGE = SERVER / "armpose"
MAX_LINES = 400
WINDOW = 6
GENERATED = re.compile(r"_pb2(_grpc)?\.pyi?$")
# Modules still over the limit or repeating a block, with who is taking them apart. An entry
# that no longer needs its exception fails the test: remove it.
KNOWN_LONG: dict[str, str] = {}
KNOWN_REPEATS: dict[str, str] = {}


def modules() -> dict[str, Path]:
    """Dotted module name -> file, for every module of the armpose package."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        if GENERATED.search(path.name):
            continue
        parts = path.relative_to(SERVER).with_suffix("").parts
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return out


def top_level_imports(path: Path, name: str, known: set[str]) -> set[str]:
    """armpose modules that ``path`` imports when it is imported (module-level statements,
    including those under ``if``/``try``; imports inside functions run later and cannot
    form an import cycle)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()

    def visit(body) -> None:
        for node in body:
            if isinstance(node, ast.Import):
                found.update(a.name for a in node.names)
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    base = ".".join(package.split(".")[: len(package.split(".")) - node.level + 1] + ([base] if base else []))
                for alias in node.names:
                    sub = f"{base}.{alias.name}"
                    found.add(sub if sub in known else base)
            elif isinstance(node, (ast.If, ast.Try)):
                visit(node.body)
                visit(node.orelse)
                for handler in getattr(node, "handlers", []):
                    visit(handler.body)
                visit(getattr(node, "finalbody", []))

    visit(tree.body)
    return {m for m in found if m in known and m != name}


def import_cycles() -> list[list[str]]:
    """Strongly connected components (size > 1) of the module-level import graph."""
    mods = modules()
    graph = {name: top_level_imports(path, name, set(mods)) for name, path in mods.items()}
    index, low, stack, on_stack, cycles = {}, {}, [], set(), []

    def connect(v: str) -> None:  # Tarjan
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                connect(w)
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
                cycles.append(sorted(component))

    for v in graph:
        if v not in index:
            connect(v)
    return cycles


def test_import_graph_has_no_cycle():
    assert len(modules()) > 40
    assert import_cycles() == []


def test_cycle_detector_sees_a_cycle(tmp_path, monkeypatch):
    pkg = tmp_path / "armpose"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from armpose import b\n")
    (pkg / "b.py").write_text("try:\n    import armpose.a\nexcept ImportError:\n    pass\n")
    (pkg / "c.py").write_text("def f():\n    from armpose import a\n")
    monkeypatch.setattr(__import__(__name__), "SERVER", tmp_path)
    monkeypatch.setattr(__import__(__name__), "PACKAGE", pkg)
    assert import_cycles() == [["armpose.a", "armpose.b"]]


def test_no_module_over_400_lines_except_generated_code():
    long = {str(p.relative_to(SERVER)): n for p in modules().values()
            if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_LINES}
    assert set(long) - set(KNOWN_LONG) == set(), f"modules over {MAX_LINES} lines: {long}"
    assert set(KNOWN_LONG) - set(long) == set(), "no longer over the limit: remove from KNOWN_LONG"


def normalised_lines(path: Path) -> list[tuple[int, str]]:
    """(line number, text) of the code lines of ``path``: comments, docstrings, imports,
    blank lines and lines of brackets only dropped, whitespace collapsed."""
    text = path.read_text(encoding="utf-8")
    skip: set[int] = set()
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            skip.update(range(node.lineno, node.end_lineno + 1))
        body = getattr(node, "body", None)
        if isinstance(body, list) and body and isinstance(body[0], ast.Expr) \
                and isinstance(body[0].value, ast.Constant) and isinstance(body[0].value.value, str):
            skip.update(range(body[0].lineno, body[0].end_lineno + 1))
    out = []
    for number, line in enumerate(text.splitlines(), 1):
        code = re.sub(r"\s+", " ", re.sub(r"#.*$", "", line)).strip()  # crude: '#' in strings is rare here
        if number in skip or not code or re.fullmatch(r"[()\[\]{},:]*", code):
            continue
        out.append((number, code))
    return out


def repeated_blocks(paths: list[Path], window: int = WINDOW) -> list[tuple[str, str]]:
    """Pairs of places ("file:first-last") whose ``window`` consecutive normalised lines are
    the same (overlapping windows in one file do not count)."""
    seen: dict[str, list[tuple[Path, int, int, int]]] = defaultdict(list)
    for path in paths:
        lines = normalised_lines(path)
        for i in range(len(lines) - window + 1):
            key = hashlib.sha1("\n".join(code for _, code in lines[i:i + window]).encode()).hexdigest()
            seen[key].append((path, i, lines[i][0], lines[i + window - 1][0]))
    pairs = set()
    for places in seen.values():
        for a in range(len(places)):
            for b in range(a + 1, len(places)):
                (pa, ia, fa, la), (pb, ib, fb, lb) = places[a], places[b]
                if pa == pb and abs(ia - ib) < window:
                    continue
                pairs.add((f"{pa.relative_to(SERVER)}:{fa}-{la}", f"{pb.relative_to(SERVER)}:{fb}-{lb}"))
    return sorted(pairs)


def test_no_block_of_six_lines_repeated_in_server():
    pairs = repeated_blocks(list(modules().values()))
    unexplained = [p for p in pairs if not any(p[0].startswith(k) or p[1].startswith(k) for k in KNOWN_REPEATS)]
    assert unexplained == [], "repeated blocks (reuse one):\n" + "\n".join(f"{a} ~ {b}" for a, b in unexplained[:20])


def test_duplicate_checker_finds_a_repeat_and_ignores_comments(tmp_path, monkeypatch):
    monkeypatch.setattr(__import__(__name__), "SERVER", tmp_path)
    block = "".join(f"x{i} = compute({i}, y) + {i}\n" for i in range(6))
    (tmp_path / "a.py").write_text('"""doc"""\nimport os\n' + block)
    (tmp_path / "b.py").write_text("def f(y):\n    # a comment\n" + "".join("    " + line + "  # note\n"
                                                                         for line in block.splitlines()))
    (tmp_path / "c.py").write_text(block.replace("x3", "z3"))
    pairs = repeated_blocks([tmp_path / "a.py", tmp_path / "b.py", tmp_path / "c.py"])
    assert pairs == [("a.py:3-8", "b.py:3-8")]


def test_one_ray_sphere_implementation():
    """The quadratic of a ray against a sphere is solved in one place of the product:
    armpose.solver.ray_sphere (the oracle's own lives in tests/oracle)."""
    pattern = re.compile(r"radius \* radius|\br1?\s*\*\*\s*2\s*-|half_chord|\bdisc(riminant)?\b\s*=")
    hits = sorted(str(p.relative_to(SERVER)) for p in modules().values() if pattern.search(p.read_text()))
    assert hits == ["armpose/solver/ray_sphere.py"]
    for gone in ("ray_sphere.py", "inverse.py", "ranking.py", "kernel.py", "reference.py"):
        assert not (PACKAGE / gone).exists(), f"armpose/{gone} came back"


def test_library_does_not_import_the_client_nor_load_files_outside_the_package():
    """Outside armpose.cli (the command line, which also drives the client), no module of
    the library imports armpose_client or reaches into the repository around the package."""
    for name, path in modules().items():
        text = path.read_text(encoding="utf-8")
        if name.startswith("armpose.cli"):
            continue
        assert not re.search(r"^\s*(from|import) armpose_client\b", text, re.M), f"{name} imports the client"
        assert not re.search(r"parents\[|spec_from_file_location|/ \"(benchmarks|models|tests)\"", text), \
            f"{name} reaches outside the package"
