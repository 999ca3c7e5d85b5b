"""The architecture's properties, checked: the core is pure and the package has no import
cycle (docs/architecture.md)."""

from __future__ import annotations

import ast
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


def _module_level_imports() -> dict[str, set[str]]:
    mods = {}
    for p in SRC.rglob("*.py"):
        parts = p.relative_to(SRC.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        mods[name] = p
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for name, p in mods.items():
        pkg = name if p.name == "__init__.py" else name.rsplit(".", 1)[0]
        for node in ast.parse(p.read_text()).body:  # module level: what importing it runs
            if not isinstance(node, ast.ImportFrom):
                continue
            if node.level:
                base = pkg.split(".")[: len(pkg.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            elif node.module and node.module.startswith("vcc_mj"):
                target = node.module
            else:
                continue
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                graph[name].add(sub if sub in mods else target)
    return {m: {t for t in ts if t in mods and t != m} for m, ts in graph.items()}


def test_there_is_no_import_cycle():
    graph = _module_level_imports()
    assert "vcc_mj.sim.supervisor" in graph and graph["vcc_mj.simulation"]  # it read the tree
    state: dict[str, int] = {}

    def visit(m: str, path: list[str]) -> None:
        state[m] = 1
        for t in graph[m]:
            assert state.get(t) != 1, " -> ".join([*path, t])
            if t not in state:
                visit(t, [*path, t])
        state[m] = 2

    for m in graph:
        if m not in state:
            visit(m, [m])
