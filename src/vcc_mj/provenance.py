"""What a result needs to be rerun: package and MuJoCo versions, git commit, config hash, and
the content of the MJCF files a ``system: mjcf`` robot is read from.

The commit: a run from a git checkout reports the checkout's (``-dirty`` with uncommitted
changes); an installed wheel reports the commit it was built from, which the build writes into
the package (``vcc_mj/build_info.json``, by setup.py's ``build_py``), or ``null`` with the reason
(built outside a git checkout, e.g. from an sdist).
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import platform
import re
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

_PACKAGE_DIR = Path(__file__).resolve().parent
#: written into the package by the build (setup.py): {"git_commit": ..., "reason": ...}
BUILD_INFO = "build_info.json"


def _git(*args: str, cwd: Path = _PACKAGE_DIR) -> str | None:
    try:
        out = subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True, timeout=10)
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


def build_commit(package_dir: Path = _PACKAGE_DIR) -> tuple[str | None, str]:
    """(commit, where it comes from) of the code that runs.

    A git checkout: its commit (:func:`git_commit`), ``"checkout"``. An installed package: the
    commit its build recorded, ``"build"``; or ``None`` and why there is none.
    """
    if package_dir == _PACKAGE_DIR:
        commit = git_commit()
        if commit is not None:
            return commit, "checkout"
    try:
        info = json.loads((package_dir / BUILD_INFO).read_text())
    except (OSError, ValueError):
        return None, "not a git checkout, and the package records no build commit"
    if info.get("git_commit"):
        return str(info["git_commit"]), "build"
    return None, str(info.get("reason") or "the build recorded no commit")


def write_build_info(source_root: Path, package_dir: Path) -> dict[str, Any]:
    """Record the commit of the checkout ``source_root`` in ``package_dir/build_info.json``
    (setup.py's build step calls it on the built package)."""
    head = _git("rev-parse", "HEAD", cwd=source_root)
    if head:
        dirty = _git("status", "--porcelain", "--untracked-files=no", cwd=source_root)
        info = {"git_commit": head + ("-dirty" if dirty else ""), "reason": None}
    else:
        info = {"git_commit": None, "reason": "built outside a git checkout (e.g. from an sdist)"}
    package_dir.mkdir(parents=True, exist_ok=True)
    (package_dir / BUILD_INFO).write_text(json.dumps(info) + "\n")
    return info


# ---- the files an MJCF robot is read from --------------------------------------------------
#: an element's tag and its attributes (MuJoCo's XML reader is lenient: comments may hold
#: "--", which a strict XML parser refuses, so the files are scanned, not parsed)
_ELEMENT = re.compile(r"<\s*([A-Za-z_][\w.-]*)([^<>]*?)/?>", re.S)
_ATTR = re.compile(r"""([A-Za-z_][\w.-]*)\s*=\s*("[^"]*"|'[^']*')""")


def _elements(text: str) -> list[tuple[str, dict[str, str]]]:
    text = re.sub(r"<!--.*?-->", "", text, flags=re.S)
    return [
        (tag, {k: v[1:-1] for k, v in _ATTR.findall(attrs)})
        for tag, attrs in _ELEMENT.findall(text)
    ]


def mjcf_sources(path: Path) -> list[Path]:
    """The MJCF file, every file it includes (recursively) and every asset file it names
    (meshes, textures, height fields, skins), as MuJoCo resolves them: includes relative to the
    main file's folder, assets relative to ``compiler/@meshdir``, ``@texturedir`` or
    ``@assetdir`` there. Files that do not exist are left out (MuJoCo refuses the model)."""
    path = Path(path).resolve()
    root = path.parent
    dirs: dict[str, Path] = {}
    out: list[Path] = []
    assets: list[tuple[str, str]] = []
    todo = [path]
    while todo:
        f = todo.pop(0)
        if f in out or not f.is_file():
            continue
        out.append(f)
        try:
            elements = _elements(f.read_text(errors="replace"))
        except OSError:
            continue
        for tag, attrs in elements:
            if tag == "compiler":
                dirs.update({k: root / attrs[k] for k in _ASSET_DIRS if attrs.get(k)})
            elif tag == "include" and attrs.get("file"):
                todo.append((root / attrs["file"]).resolve())
            elif attrs.get("file"):
                assets.append((tag, attrs["file"]))
    for tag, name in assets:  # after every compiler element is read
        base = dirs.get("texturedir" if tag == "texture" else "meshdir", dirs.get("assetdir", root))
        f = (base / name).resolve()
        if f.is_file() and f not in out:
            out.append(f)
    return out


_ASSET_DIRS = ("assetdir", "meshdir", "texturedir")


def mjcf_digests(path: Path) -> dict[str, str]:
    """SHA-256 of each of :func:`mjcf_sources`, keyed by its path relative to the MJCF's
    folder (the same on every machine that has the same files)."""
    root = Path(path).resolve().parent
    out = {}
    for f in mjcf_sources(Path(path)):
        try:
            key = f.relative_to(root).as_posix()
        except ValueError:
            key = f.as_posix()
        out[key] = hashlib.sha256(f.read_bytes()).hexdigest()
    return out


def provenance(
    command: Sequence[str] | None = None, *, mjcf_files: dict[str, str] | None = None
) -> dict[str, Any]:
    """Versions, commit, time and command line of a run (metrics.json ``provenance``), and for
    a ``system: mjcf`` robot the SHA-256 of its MJCF files (:func:`mjcf_digests`)."""
    import mujoco
    import numpy
    import scipy

    from . import __version__

    commit, source = build_commit()
    out = {
        "vcc_mj_version": __version__,
        "mujoco_version": mujoco.__version__,
        "numpy_version": numpy.__version__,
        "scipy_version": scipy.__version__,
        "python_version": platform.python_version(),
        "platform": platform.platform(),
        "git_commit": commit,
        # "checkout", "build" (the commit an installed wheel was built from), or why it is null
        "git_commit_source": source,
        "command": list(command) if command is not None else list(sys.argv),
        "created_at": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
    }
    if mjcf_files is not None:
        out["mjcf_files"] = dict(mjcf_files)
    return out
