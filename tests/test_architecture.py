"""The package's architecture: one-way layers, no import cycle, no module over 400 lines.

Every module of the installed packages is read as source (ast, not imported), so an
import inside a function or under `if TYPE_CHECKING` counts as much as one at the top.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SOURCES = {"t3kr": ROOT / "t3kr", "t3kr.control": ROOT / "control", "t3kr.identification": ROOT / "identification"}
"""Import name → folder of each package (setuptools package-dir)."""

LAYERS = (
    ("t3kr.errors",),
    ("t3kr.checks",),
    ("t3kr.control",),
    ("t3kr.engine",),
    ("t3kr.model", "t3kr.serial"),
    ("t3kr.mujoco",),
    ("t3kr.trajectory",),
    ("t3kr.experiments",),
    ("t3kr.identification",),
    ("t3kr.viewer",),
    ("t3kr.jobs",),
    ("t3kr",),
    ("t3kr.cli",),
)
"""Lowest first. A module may import from its own unit and from the units of lower layers;
units of one layer do not import each other (the T3KR model and the serial arms are peers).
`t3kr` is the facade (`t3kr/__init__.py`, the public names), `t3kr.cli` the command line."""

MAX_LINES = 400


def _module_name(package: str, folder: Path, path: Path) -> str:
    parts = list(path.relative_to(folder).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join([package, *parts])


def _modules() -> dict[str, Path]:
    modules = {}
    for package, folder in SOURCES.items():
        for path in sorted(folder.rglob("*.py")):
            if package == "t3kr" and path.relative_to(folder).parts[0] in ("control", "identification"):
                continue
            modules[_module_name(package, folder, path)] = path
    return modules


MODULES = _modules()


def _resolve(name: str) -> str | None:
    """The module of ours that `import name` loads last (`t3kr.model.robot.T3KR` → `t3kr.model.robot`)."""
    while name:
        if name in MODULES:
            return name
        name = name.rpartition(".")[0]
    return None


def imports_of(module: str) -> set[str]:
    """The modules of ours that `module` imports, anywhere in its source."""
    path = MODULES[module]
    is_package = path.name == "__init__.py"
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = module.split(".")
                anchor = anchor[: len(anchor) - node.level + (1 if is_package else 0)]
                base = ".".join(anchor + ([base] if base else []))
            names = [f"{base}.{alias.name}" for alias in node.names]
        else:
            continue
        for name in names:
            target = _resolve(name)
            if target is not None and target != module:
                found.add(target)
    return found


def unit_of(module: str) -> str:
    """The layered unit a module belongs to: its longest prefix among `LAYERS`."""
    units = [unit for layer in LAYERS for unit in layer if module == unit or module.startswith(unit + ".")]
    if not units:
        raise AssertionError(f"module {module} is in no layer: add its package to LAYERS")
    return max(units, key=len)


def layer_of(unit: str) -> int:
    return next(i for i, layer in enumerate(LAYERS) if unit in layer)


def layer_violations(graph: dict[str, set[str]]) -> list[str]:
    """Imports against the layers, as "importer -> imported (why)"."""
    problems = []
    for module, targets in sorted(graph.items()):
        unit = unit_of(module)
        for target in sorted(targets):
            target_unit = unit_of(target)
            if target_unit == unit:
                continue
            if layer_of(target_unit) >= layer_of(unit):
                where = "the same layer as" if layer_of(target_unit) == layer_of(unit) else "a higher layer than"
                problems.append(f"{module} -> {target} ({target_unit} is in {where} {unit})")
    return problems


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The import cycles of `graph` (one per strongly connected component of more than one module)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for target in sorted(graph.get(node, ())):
            if target not in index:
                visit(target)
                low[node] = min(low[node], low[target])
            elif target in on_stack:
                low[node] = min(low[node], index[target])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == node:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return found


@pytest.fixture(scope="module")
def graph() -> dict[str, set[str]]:
    return {module: imports_of(module) for module in MODULES}


def test_the_packages_are_found():
    assert {"t3kr.model.robot", "t3kr.control.rise", "t3kr.identification.identify", "t3kr.cli"} <= set(MODULES)


def test_imports_follow_the_layers(graph):
    assert layer_violations(graph) == []


def test_there_is_no_import_cycle(graph):
    assert cycles(graph) == []


def test_control_knows_nothing_of_the_robot(graph):
    for module, targets in graph.items():
        if unit_of(module) == "t3kr.control":
            # t3kr.checks is as generic as the errors: numpy and t3kr.errors alone.
            assert {unit_of(t) for t in targets} <= {"t3kr.control", "t3kr.checks", "t3kr.errors"}, module


def test_the_checks_import_only_the_errors(graph):
    assert graph["t3kr.checks"] <= {"t3kr.errors"}


@pytest.mark.parametrize("folder", ["t3kr", "control", "identification", "examples", "studies", "benchmarks"])
def test_no_module_is_over_400_lines(folder):
    long = {}
    for path in (ROOT / folder).rglob("*.py"):
        lines = len(path.read_text(encoding="utf-8").splitlines())
        if lines > MAX_LINES:
            long[str(path.relative_to(ROOT))] = lines
    assert long == {}


# The checks themselves, on graphs made up for the purpose: each must catch what it is for.


def test_an_import_against_the_layers_is_caught():
    graph = {"t3kr.model.robot": {"t3kr.experiments.run"}, "t3kr.experiments.run": set()}
    assert layer_violations(graph) == [
        "t3kr.model.robot -> t3kr.experiments.run (t3kr.experiments is in a higher layer than t3kr.model)"
    ]


def test_peers_of_one_layer_may_not_import_each_other():
    assert layer_violations({"t3kr.serial.robot": {"t3kr.model.kinematics"}, "t3kr.model.kinematics": set()})


def test_importing_the_facade_from_inside_is_caught():
    assert layer_violations({"t3kr.viewer.scene": {"t3kr"}, "t3kr": set()})


def test_a_cycle_is_caught():
    graph = {"t3kr.viewer.a": {"t3kr.viewer.b"}, "t3kr.viewer.b": {"t3kr.viewer.c"}, "t3kr.viewer.c": {"t3kr.viewer.a"}}
    assert cycles(graph) == [["t3kr.viewer.a", "t3kr.viewer.b", "t3kr.viewer.c"]]


def test_imports_inside_functions_are_read(tmp_path, monkeypatch):
    source = tmp_path / "lazy.py"
    source.write_text("def f():\n    from t3kr.viewer.replay import write_replay\n", encoding="utf-8")
    monkeypatch.setitem(MODULES, "t3kr.model.lazy", source)
    assert imports_of("t3kr.model.lazy") == {"t3kr.viewer.replay"}
