"""What a result needs to be rerun: package and MuJoCo versions, git commit, config hash."""

from __future__ import annotations

import datetime as _dt
import platform
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from . import __version__

_PACKAGE_DIR = Path(__file__).resolve().parent


def _git(*args: str) -> str | None:
    try:
        out = subprocess.run(
            ["git", *args], cwd=_PACKAGE_DIR, capture_output=True, text=True, timeout=5
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


def git_commit() -> str | None:
    """The commit of the source tree this package runs from, if it is a git checkout.

    ``None`` when git is missing, the tree has no commit yet, or the package is installed outside
    its repository (a site-packages folder inside some *other* repository must not report that
    repository's commit). A ``-dirty`` suffix marks uncommitted changes to tracked files.
    """
    top = _git("rev-parse", "--show-toplevel")
    if top is None:
        return None
    try:
        _PACKAGE_DIR.relative_to(Path(top).resolve() / "src" / "vcc_mj")
    except ValueError:
        return None
    head = _git("rev-parse", "HEAD")
    if not head:
        return None
    dirty = _git("status", "--porcelain", "--untracked-files=no")
    return head + ("-dirty" if dirty else "")


def provenance(command: Sequence[str] | None = None) -> dict[str, Any]:
    """Versions, commit, time and command line of a run (metrics.json ``provenance``)."""
    import mujoco
    import numpy
    import scipy

    return {
        "vcc_mj_version": __version__,
        "mujoco_version": mujoco.__version__,
        "numpy_version": numpy.__version__,
        "scipy_version": scipy.__version__,
        "python_version": platform.python_version(),
        "platform": platform.platform(),
        "git_commit": git_commit(),
        "command": list(command) if command is not None else list(sys.argv),
        "created_at": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
    }
