"""The studies: long measurements that write the numbers, tables and figures of docs/.

Each study is a module with ``main(argv) -> int`` and its own options, run as
``vcc-mj study NAME [options]`` (``vcc-mj study --list``; ``vcc-mj study NAME --help``). The
module's docstring says what it measures and which page it writes; its first line is the
one-line description ``--list`` prints. Run inside a checkout a study writes its docs/ page by
default, with its figures and the compact summary the page is rendered from, and its raw
per-run results into results/<study>/ (not versioned); ``--page-only`` rewrites a page from its
committed summary alone (:mod:`vcc_mj.studies.common`). Elsewhere a study needs the output
paths (``--out``, ``--doc``, ``--write``, ``--work``).
"""

from __future__ import annotations

import ast
import importlib
from collections.abc import Callable, Sequence
from importlib import resources

from ..errors import ConfigError

#: study name -> module of vcc_mj.studies (``global`` is a Python keyword)
STUDIES: dict[str, str] = {
    "robustness": "robustness",
    "global": "global_maps",
    "compare": "compare",
    "servo_fidelity": "servo_fidelity",
    "physics_defaults": "physics_defaults",
    "physics_table": "physics_table",
    "space_roa": "space_roa",
    "hopping_design": "hopping_design",
    "gains": "gains",
    "switch_time": "switch_time",
    "any_robot_map": "any_robot_map",
    "n_joints": "n_joints",
    "envs_success": "envs_success",
    "plot_roa": "plot_roa",
    "design_atlas": "design_atlas",
}

#: modules a study needs beyond the dependencies, and the extra that brings them
_EXTRAS = {"gymnasium": "rl"}


def describe(name: str) -> str:
    """The first line of the study's module docstring (read without importing the module)."""
    source = module_source(name)
    doc = ast.get_docstring(ast.parse(source)) or ""
    return doc.strip().splitlines()[0] if doc.strip() else ""


def module_source(name: str) -> str:
    """The source of the study's module: ``<module>.py``, or ``<module>/__init__.py`` for a
    study that is a package."""
    root = resources.files(__name__)
    single = root.joinpath(f"{_module_name(name)}.py")
    if single.is_file():
        return single.read_text()
    return root.joinpath(_module_name(name), "__init__.py").read_text()


def _module_name(name: str) -> str:
    try:
        return STUDIES[name]
    except KeyError:
        import difflib

        close = difflib.get_close_matches(name, STUDIES, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ConfigError(
            f"study {name!r}: no such study{hint}; the studies are: {', '.join(STUDIES)} "
            "(vcc-mj study --list)"
        ) from None


def load(name: str) -> Callable[[Sequence[str] | None], int]:
    """The ``main`` of study ``name`` (:class:`ConfigError` for an unknown name or a missing
    optional dependency)."""
    module = _module_name(name)
    try:
        mod = importlib.import_module(f"{__name__}.{module}")
    except ModuleNotFoundError as exc:
        missing = (exc.name or "").split(".")[0]
        if missing not in _EXTRAS:
            raise
        raise ConfigError(
            f"study {name!r} needs {missing}, which is not installed: "
            f"pip install 'vcc-mj[{_EXTRAS[missing]}]'"
        ) from None
    return mod.main


def run(name: str, argv: Sequence[str] | None = None) -> int:
    """Run study ``name`` with its command-line options ``argv`` (none: its defaults); its exit
    code."""
    return load(name)(list(argv or ()))


__all__ = ["STUDIES", "describe", "load", "module_source", "run"]
