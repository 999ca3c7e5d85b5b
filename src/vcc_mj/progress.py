"""Progress bars (tqdm) for long runs, videos and studies: only on a terminal.

A bar goes to stderr and only when stderr is a TTY, so logs, pipes and CI output stay clean
(tqdm's own ``disable=None`` rule). tqdm is a dependency, but a bar is a convenience: without
tqdm nothing is shown.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from typing import IO, Any, TypeVar

T = TypeVar("T")


def on_terminal(stream: IO[str] | None = None) -> bool:
    """Whether ``stream`` (default: stderr) is a terminal."""
    stream = sys.stderr if stream is None else stream
    isatty = getattr(stream, "isatty", None)
    try:
        return bool(isatty and isatty())
    except (ValueError, OSError):  # a closed stream
        return False


def _tqdm() -> Any:
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    return tqdm


@contextmanager
def time_bar(
    desc: str, total: float, *, enabled: bool = True, stream: IO[str] | None = None
) -> Iterator[Callable[[float], None] | None]:
    """A bar over simulated time [s]; yields ``tick(t)`` for a ``progress=`` callback, or None
    when no bar is shown (not a terminal, ``enabled`` false, no tqdm)."""
    stream = sys.stderr if stream is None else stream
    tqdm = _tqdm()
    if not enabled or tqdm is None or not on_terminal(stream):
        yield None
        return
    bar = tqdm(
        total=float(total),
        desc=desc,
        unit="sim s",
        file=stream,
        leave=False,
        bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s simulated [{elapsed}<{remaining}]",
    )

    def tick(t: float) -> None:
        bar.update(min(float(t), bar.total) - bar.n)

    try:
        yield tick
    finally:
        bar.close()


def iter_bar(
    iterable: Iterable[T],
    desc: str,
    *,
    total: int | None = None,
    unit: str = "it",
    stream: IO[str] | None = None,
) -> Iterable[T]:
    """``iterable`` with a bar on a terminal, else ``iterable`` itself."""
    stream = sys.stderr if stream is None else stream
    tqdm = _tqdm()
    if tqdm is None or not on_terminal(stream):
        return iterable
    return tqdm(iterable, desc=desc, total=total, unit=unit, file=stream, leave=False)


__all__ = ["iter_bar", "on_terminal", "time_bar"]
