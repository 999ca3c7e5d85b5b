"""Exceptions that separate user mistakes from failures of a run."""

from __future__ import annotations

import difflib
from collections.abc import Iterable


def did_you_mean(word: str, options: Iterable[str]) -> str:
    """`` (did you mean 'x'?)`` for the option closest to a mistyped ``word``, or ""."""
    close = difflib.get_close_matches(word, list(options), n=1, cutoff=0.5)
    return f" (did you mean {close[0]!r}?)" if close else ""


class VCCError(Exception):
    """Base class of every error this package raises on purpose."""


class ConfigError(VCCError):
    """A configuration (file or ``--set`` override) is invalid.

    The message names the field, the offending value and the allowed range, and is meant to be
    shown to the user as it is, without a traceback.

    Parameters
    ----------
    message
        the one-paragraph explanation.
    fields
        dotted names of the config fields the error is about (``"gains.lambda2"``); used to name
        the ``--set`` override that caused it.
    """

    def __init__(self, message: str, *, fields: Iterable[str] = ()) -> None:
        super().__init__(message)
        self.fields: tuple[str, ...] = tuple(fields)


class ClosedFormError(ConfigError):
    """The closed-form first integral does not exist for these parameters (alpha <= |beta|)."""


class RunFailure(VCCError):
    """A simulation stopped early: NaN, a singular control matrix, a MuJoCo warning, ...

    ``reason`` is a short machine-readable tag, ``message`` the human explanation.
    """

    def __init__(self, reason: str, message: str) -> None:
        super().__init__(message)
        self.reason = reason
        self.message = message


class Terminated(KeyboardInterrupt):
    """SIGTERM turned into an interruption, so that it saves partial results like Ctrl-C does.

    A subclass of :class:`KeyboardInterrupt`: every ``except KeyboardInterrupt`` that saves a
    partial result handles ``kill <pid>`` too.
    """

    signal_name = "SIGTERM"


def interruption_name(exc: BaseException) -> str:
    """``"SIGTERM"`` for :class:`Terminated`, ``"SIGINT (Ctrl-C)"`` for a KeyboardInterrupt."""
    return getattr(exc, "signal_name", "SIGINT (Ctrl-C)")
