"""Atomic file writing: a file is either complete or absent, never truncated.

Every output goes to a hidden temporary file in the destination folder (``.NAME.XXXX.tmp``),
is flushed and fsync'ed, and is then renamed over the destination with :func:`os.replace`, which
is atomic on POSIX. A run killed at any moment (Ctrl-C, ``kill``, ``kill -9``, power loss after
the rename) leaves the previous file or the new one, complete; at worst a stray ``.tmp`` file,
never a truncated result.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO, Any

from .errors import ConfigError


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _fsync_dir(folder: Path) -> None:
    """Make the rename itself durable (best effort: not every filesystem allows it)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path beside ``path`` for writers that want a file name (savefig, imageio).

    The file is renamed to ``path`` when the block ends without an exception, and removed
    otherwise. The temporary name keeps ``path``'s suffix, so writers that choose the format by
    extension work.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(
        prefix=f".{path.stem}.", suffix=f".tmp{path.suffix}", dir=path.parent
    )
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        with open(tmp_path, "rb+") as f:
            os.fsync(f.fileno())
        os.chmod(tmp_path, 0o666 & ~_umask())
        os.replace(tmp_path, path)
        _fsync_dir(path.parent)
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise


def refuse_nonempty_folder(path: Path, force: bool, otherwise: str) -> list[str]:
    """The names in the folder ``--out`` names; refuses a file, or a non-empty folder without
    ``force`` (nothing is overwritten then). ``otherwise`` ends the message: what else to do.

    Raises
    ------
    ConfigError
        ``path`` is a file, or a folder with files in it and ``force`` is false.
    """
    if path.exists() and not path.is_dir():
        raise ConfigError(f"--out {str(path)!r}: exists and is not a folder")
    existing = sorted(p.name for p in path.iterdir()) if path.is_dir() else []
    if existing and not force:
        shown = ", ".join(existing[:5]) + (", ..." if len(existing) > 5 else "")
        raise ConfigError(
            f"--out {str(path)!r}: the folder exists and is not empty ({shown}); nothing was "
            f"overwritten. Pass --force to replace its files, or {otherwise}"
        )
    return existing


def atomic_write(
    path: str | Path, writer: Callable[[IO[Any]], None], *, binary: bool = False
) -> Path:
    """Write through ``writer(fileobj)`` into a temporary file beside ``path``, then rename.

    ``os.replace`` is atomic on POSIX, so a run interrupted at any moment leaves the old file, or
    the new one, complete.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, 0o666 & ~_umask())  # mkstemp's 0600 would otherwise stick to the result
        with os.fdopen(fd, "wb" if binary else "w", **({} if binary else {"newline": ""})) as f:
            writer(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
        _fsync_dir(path.parent)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def json_safe(obj: Any) -> Any:
    """``obj`` with NaN/Inf floats replaced by the strings ``"nan"``, ``"inf"``, ``"-inf"``.

    Strict JSON has no NaN; a failed run's metrics may contain one, and must still be readable
    by every JSON parser.
    """
    import numpy as np

    if isinstance(obj, dict):
        return {str(k): json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [json_safe(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return json_safe(obj.tolist())
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return repr(obj)
    return obj


def write_json(path: str | Path, data: Any) -> Path:
    """Write strict JSON (no NaN; see :func:`json_safe`) atomically."""
    safe = json_safe(data)
    return atomic_write(
        path, lambda f: json.dump(safe, f, indent=2, allow_nan=False, default=_jsonable)
    )


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` atomically."""
    return atomic_write(path, lambda f: f.write(text))


def write_section(path: str | Path, name: str, text: str, *, title: str | None = None) -> Path:
    """Replace the generated section ``name`` of a markdown file, keeping everything else.

    Several benchmark scripts share one report (``docs/performance.md``): each owns the text
    between ``<!-- begin NAME -->`` and ``<!-- end NAME -->`` and rewrites only that, so running
    one script never erases another's numbers. A missing file starts with ``title``; a missing
    section is appended. The file is written atomically.
    """
    path = Path(path)
    begin, end = f"<!-- begin {name} -->", f"<!-- end {name} -->"
    block = f"{begin}\n{text.strip()}\n{end}"
    old = path.read_text() if path.exists() else (f"# {title}\n" if title else "")
    i, j = old.find(begin), old.find(end)
    if (i < 0) != (j < 0) or j < i:
        raise ValueError(f"{path}: section markers of {name!r} are unbalanced")
    if i < 0:
        new = old.rstrip("\n") + ("\n\n" if old.strip() else "") + block + "\n"
    else:
        new = old[:i] + block + old[j + len(end) :]
    return write_text(path, new)


def _jsonable(obj: Any) -> Any:
    import numpy as np

    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"cannot write {type(obj).__name__} to JSON")
