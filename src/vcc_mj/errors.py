"""Exceptions that separate user mistakes from failures of a run."""

from __future__ import annotations


class VCCError(Exception):
    """Base class of every error this package raises on purpose."""


class ConfigError(VCCError):
    """A configuration (file or ``--set`` override) is invalid.

    The message names the field, the offending value and the allowed range, and is meant to be
    shown to the user as it is, without a traceback.
    """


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
