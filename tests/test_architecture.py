"""The architecture's properties, checked: the core is pure and the package has no import
cycle (docs/architecture.md)."""

from __future__ import annotations

import ast
import os
import subprocess
import sys
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "vcc_mj"


def test_the_core_imports_neither_the_config_nor_mujoco_nor_a_simulator():
    code = (
        "import sys; import vcc_mj.core.control, vcc_mj.core.schedules, vcc_mj.core.systems, "
        "vcc_mj.core.first_integral; "
        "bad = [m for m in sys.modules if m in ('mujoco', 'vcc_mj.config', 'yaml') "
        "or m.startswith(('vcc_mj.sim', 'vcc_mj.multibody', 'vcc_mj.scenario'))]; "
        "print(','.join(bad))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", out.stdout


def test_importing_the_package_or_its_core_has_no_side_effect():
    """MUJOCO_GL stays as the user left it: it is chosen where something renders."""
    code = (
        "import os, vcc_mj, vcc_mj.core.control, vcc_mj.core.schedules, vcc_mj.robots; "
        "print('MUJOCO_GL' in os.environ)"
    )
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env
    )
    assert out.stdout.strip() == "False", out.stdout


def _modules() -> dict[str, Path]:
    mods = {}
    for p in SRC.rglob("*.py"):
        parts = p.relative_to(SRC.parent).with_suffix("").parts
        mods[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = p
    return mods


def _type_checking_only(tree: ast.AST) -> set[int]:
    """Nodes under ``if TYPE_CHECKING:``: read by type checkers, never run."""
    out: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            out |= {id(n) for b in node.body for n in ast.walk(b)}
    return out


def _imports(name: str, path: Path) -> list[tuple[str, str | None, int]]:
    """(module, imported name or None, line) of every import the module can run: at module
    level and inside functions (a function-level import is an import all the same)."""
    pkg = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    tree = ast.parse(path.read_text())
    skip = _type_checking_only(tree)
    out: list[tuple[str, str | None, int]] = []
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.Import):
            out += [(a.name, None, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = pkg.split(".")
                base = parts[: len(parts) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            out += [(target, a.name, node.lineno) for a in node.names]
    return out


def _import_graph() -> dict[str, set[str]]:
    mods = _modules()
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for name, p in mods.items():
        for target, alias, _ in _imports(name, p):
            sub = f"{target}.{alias}" if alias else target
            graph[name].add(sub if sub in mods else target)
    return {m: {t for t in ts if t in mods and t != m} for m, ts in graph.items()}


def test_there_is_no_import_cycle():
    """Among vcc_mj's modules, counting imports inside functions too."""
    graph = _import_graph()
    assert "vcc_mj.sim.supervisor" in graph and graph["vcc_mj.simulation"]  # it read the tree
    assert "vcc_mj.multibody.reduce" in graph["vcc_mj.config.validation"]  # a function-level import
    state: dict[str, int] = {}

    def visit(m: str, path: list[str]) -> None:
        state[m] = 1
        for t in sorted(graph[m]):
            assert state.get(t) != 1, " -> ".join([*path, t])
            if t not in state:
                visit(t, [*path, t])
        state[m] = 2

    for m in graph:
        if m not in state:
            visit(m, [m])


def test_the_core_imports_only_numpy_scipy_the_standard_library_and_errors():
    allowed = {"numpy", "scipy", *sys.stdlib_module_names}
    bad = []
    for name, p in _modules().items():
        if not name.startswith("vcc_mj.core"):
            continue
        for target, _, line in _imports(name, p):
            top = target.split(".")[0]
            ok = (
                target.startswith("vcc_mj.core")
                or target == "vcc_mj.errors"
                or (top != "vcc_mj" and top in allowed)
            )
            if not ok:
                bad.append(f"{p.relative_to(SRC.parent)}:{line} imports {target}")
    assert not bad, bad


def test_no_private_name_is_imported_across_modules():
    """``from vcc_mj.x import _name`` (or ``from .x import _name``): a name another module
    needs is an interface, and public."""
    bad = []
    for name, p in _modules().items():
        for target, alias, line in _imports(name, p):
            private = alias is not None and alias.startswith("_") and not alias.startswith("__")
            if private and target.startswith("vcc_mj"):
                bad.append(f"{p.relative_to(SRC.parent)}:{line} imports {alias} from {target}")
    assert not bad, bad


def _robot_names_compared(tree: ast.AST, names: set[str]) -> list[int]:
    """Lines where a robot's name is compared (==, !=, in, not in a literal of names)."""
    lines = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Compare):
            continue
        membership = all(isinstance(op, ast.In | ast.NotIn) for op in node.ops)
        # '"mjcf" in raw' looks a section up; 'system in ("a", "b")' compares names
        sides = node.comparators if membership else [node.left, *node.comparators]
        literals = []
        for s in sides:
            if isinstance(s, ast.Constant):
                literals.append(s.value)
            elif isinstance(s, ast.Tuple | ast.List | ast.Set):
                literals += [e.value for e in s.elts if isinstance(e, ast.Constant)]
        if any(isinstance(v, str) and v in names for v in literals):
            lines.append(node.lineno)
    return lines


def test_no_robot_name_is_compared_outside_the_robots_modules():
    """What differs between robots is asked of the robot's module (robots.get(name)), never
    decided by comparing its name: a new robot needs no edit elsewhere."""
    from vcc_mj import robots

    names = set(robots.names())
    assert {"space_robot", "hopping_robot", "mjcf"} <= names  # the check reads the registry
    bad = []
    for path in SRC.rglob("*.py"):
        if path.is_relative_to(SRC / "robots"):
            continue
        for line in _robot_names_compared(ast.parse(path.read_text()), names):
            bad.append(f"{path.relative_to(SRC.parent)}:{line}")
    assert not bad, bad
    # and the check can fail: it finds the comparison of a name
    assert _robot_names_compared(ast.parse('x = cfg.system == "space_robot"'), names) == [1]
    lookup = 'x = s in ("mjcf", "a")\ny = "mjcf" in raw'
    assert _robot_names_compared(ast.parse(lookup), names) == [1]
