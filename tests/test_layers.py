"""One way up: the import graph, derived from the code, against docs/architecture.md's table.

Every ``import`` of the package is read from the source (function-level imports too; those
under ``if TYPE_CHECKING:`` run never and are left out). Each module or subpackage imports
only the rows above its own in the table, and no modules import each other in a
cycle, inside a subpackage either.
"""

import ast
import re
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "pmwm_pin"


#: The folders that are layers: their modules (or subpackages) are the table's units.
LAYERS = ("support", "design", "model", "analysis", "outputs", "tasks")


def _rows() -> dict[str, int]:
    """The table's units (``task``, ``model/kinematics``, ``tasks/nc`` …) and their rows."""
    text = (ROOT / "docs" / "architecture.md").read_text()
    table = text[text.index("One way up"):].split("\n## ")[0]
    rank = {}
    for k, line in enumerate(ln for ln in table.splitlines() if re.match(r"^\| `", ln)):
        for name in re.findall(r"`([a-z_/]+?)(?:\.py|/)`", line.split("|")[1]):
            rank[name] = k
    return rank


def _unit(name: str) -> str | None:
    """The table's unit of module ``name`` (None: the package or a layer's own ``__init__``)."""
    parts = name.split(".")[1:]
    if not parts or (parts[0] in LAYERS and len(parts) == 1):
        return None
    return "/".join(parts[:2]) if parts[0] in LAYERS else parts[0]


def _modules() -> dict[str, Path]:
    out = {}
    for f in sorted(PACKAGE.rglob("*.py")):
        parts = f.relative_to(ROOT).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = f
    return out


def _imports(name: str, path: Path) -> set[str]:
    """The package's modules ``name`` imports (what it names, and the modules it takes from)."""
    tree = ast.parse(path.read_text())
    typing_only = {id(n) for block in ast.walk(tree) if isinstance(block, ast.If)
                   and getattr(block.test, "id", "") == "TYPE_CHECKING"
                   for n in ast.walk(block)}
    out: set[str] = set()
    for node in ast.walk(tree):
        if id(node) in typing_only:
            continue
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".")
                if path.name != "__init__.py":
                    base = base[:-1]
                base = base[:len(base) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            out |= {module, *(f"{module}.{a.name}" for a in node.names)}
        elif isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
    return {m for m in out if m.startswith("pmwm_pin")}


def _graph() -> dict[str, set[str]]:
    modules = _modules()
    graph = defaultdict(set)
    for name, path in modules.items():
        for target in _imports(name, path) & set(modules):
            if target != name and not name.startswith(target + "."):  # its own package
                graph[name].add(target)
    return graph


def test_each_unit_imports_only_the_rows_above_it():
    rank = _rows()
    units = {_unit(name) for name in _modules()} - {None}
    assert units == set(rank), f"table vs code: {sorted(units ^ set(rank))}"
    upward = [(name, target) for name, targets in _graph().items() for target in targets
              if None not in (_unit(name), _unit(target)) and _unit(name) != _unit(target)
              and rank[_unit(target)] > rank[_unit(name)]]
    assert not upward, upward


def test_the_folders_are_the_layers_in_order():
    """A layer folder's rows are together, and the folders come in the order of LAYERS."""
    rank = _rows()
    spans = {layer: [r for u, r in rank.items() if u.startswith(layer + "/")] for layer in LAYERS}
    for layer, rows in spans.items():
        assert rows and max(rows) - min(rows) + 1 == len(rows), layer
    starts = [min(spans[layer]) for layer in LAYERS]
    assert starts == sorted(starts)
    assert not [f for f in PACKAGE.glob("*.py") if f.stem not in
                {"__init__", "exceptions", "validation", "task", "robot", "registry"}]


def test_the_robot_facade_is_used_at_the_top_alone():
    """The library computes on the core model; only the CLI and the loaders build a Robot."""
    top = {"pmwm_pin", "pmwm_pin.robot", "pmwm_pin.registry"}
    users = {name for name, targets in _graph().items() if "pmwm_pin.robot" in targets}
    assert {u for u in users if u not in top and not u.startswith("pmwm_pin.cli")} == set()


def test_no_modules_import_each_other_in_a_cycle():
    graph = _graph()
    seen: dict[str, int] = {}  # 1 on the path, 2 done

    def walk(node: str, path: list[str]) -> list[str] | None:
        seen[node] = 1
        for nxt in sorted(graph[node]):
            if seen.get(nxt) == 1:
                return path + [node, nxt]
            if nxt not in seen:
                found = walk(nxt, path + [node])
                if found:
                    return found
        seen[node] = 2
        return None

    for start in sorted(graph):
        if start not in seen:
            cycle = walk(start, [])
            assert cycle is None, " -> ".join(cycle)


def test_a_design_needs_numpy_alone():
    """``pmwm_pin.design`` builds and checks a design without Pinocchio or coal."""
    code = ("import sys; from pmwm_pin.design import Design; d = Design.case('II'); "
            "print(sorted(m for m in ('pinocchio', 'coal', 'xacro') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120).stdout
    assert out.strip() == "[]"


def test_the_checks_see_an_upward_import(tmp_path, monkeypatch):
    """The derivation finds what it is meant to: a function-level import counts."""
    fake = tmp_path / "pmwm_pin"
    fake.mkdir()
    (fake / "__init__.py").write_text("")
    (fake / "a.py").write_text("def f():\n    from . import b\n")
    (fake / "b.py").write_text("from .a import f\n")
    monkeypatch.setattr(sys.modules[__name__], "PACKAGE", fake)
    monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
    graph = _graph()
    assert graph["pmwm_pin.a"] == {"pmwm_pin.b"} and graph["pmwm_pin.b"] == {"pmwm_pin.a"}


def test_no_dead_code():
    """vulture finds nothing unused in the package, its users being the tests, tools,
    benchmarks and notebooks (and tools/vulture_whitelist.py, whose names say why)."""
    out = subprocess.run([sys.executable, "-m", "vulture", "pmwm_pin", "tests", "tools",
                          "benchmarks", "notebooks", "tools/vulture_whitelist.py",
                          "--min-confidence", "60"], cwd=ROOT, capture_output=True, text=True,
                         timeout=300)
    dead = [line for line in out.stdout.splitlines() if line.startswith("pmwm_pin")]
    assert not dead, "\n".join(dead)
    assert out.returncode in (0, 3), out.stderr  # 3: findings, in the tests' fixtures only



def test_modules_fit_in_a_head():
    """At most 400 lines a module, and a cyclomatic complexity of at most 10 a function or
    method as radon counts it."""
    from radon.complexity import cc_visit

    long = {f.relative_to(ROOT).as_posix(): n for f in PACKAGE.rglob("*.py")
            if (n := len(f.read_text().splitlines())) > 400}
    assert long == {}
    def blocks(text):  # functions and methods (a class's own number is its methods')
        for b in cc_visit(text):
            yield from getattr(b, "methods", [b])

    complex_ = {f"{f.relative_to(ROOT).as_posix()}:{b.fullname}": b.complexity
                for f in PACKAGE.rglob("*.py") for b in blocks(f.read_text())
                if b.complexity > 10}
    assert complex_ == {}
