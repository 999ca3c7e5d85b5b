"""The schema language of the config: field kinds (numbers with units and ranges, choices,
names, flags, whole turns) and the check of one section against its fields."""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from ..errors import ConfigError, did_you_mean
from .expressions import parse_number


# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Num:
    """A numeric field with an allowed range (``gt``/``ge``/``lt``/``le``)."""

    unit: str = ""
    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    required: bool = True
    default: float | None = None
    integer: bool = False
    #: why the range is what it is, appended to an out-of-range message
    why: str = ""

    def describe(self) -> str:
        parts = []
        if self.gt is not None:
            parts.append(f"> {self.gt:g}")
        if self.ge is not None:
            parts.append(f">= {self.ge:g}")
        if self.lt is not None:
            parts.append(f"< {self.lt:g}")
        if self.le is not None:
            parts.append(f"<= {self.le:g}")
        rng = " and ".join(parts) if parts else "any finite number"
        return rng + (f" [{self.unit}]" if self.unit else "")

    def check(self, value: Any, field: str) -> float:
        try:
            v = parse_number(value, field)
        except ConfigError as exc:
            raise ConfigError(f"{exc} (allowed: {self.describe()})", fields=exc.fields) from None
        ok = (
            (self.gt is None or v > self.gt)
            and (self.ge is None or v >= self.ge)
            and (self.lt is None or v < self.lt)
            and (self.le is None or v <= self.le)
        )
        if not ok:
            raise ConfigError(
                f"{field} = {value!r} is out of range: allowed {self.describe()}"
                + (f". {self.why}" if self.why else ""),
                fields=[field],
            )
        if self.integer:
            if v != int(v):
                raise ConfigError(
                    f"{field} = {value!r} must be a whole number ({self.describe()})",
                    fields=[field],
                )
            return int(v)
        return v


@dataclass(frozen=True)
class Choice:
    choices: tuple[str, ...]
    required: bool = True
    default: str | None = None

    def check(self, value: Any, field: str) -> str:
        if not isinstance(value, str) or value not in self.choices:
            hint = did_you_mean(str(value), self.choices)
            raise ConfigError(
                f"{field} = {value!r} is not allowed: choose one of {', '.join(self.choices)}"
                f"{hint}",
                fields=[field],
            )
        return value


@dataclass(frozen=True)
class Text:
    required: bool = True
    default: str | None = None
    #: a name that becomes part of a folder name: letters, digits, '_', '-', '.'
    name: bool = False

    def check(self, value: Any, field: str) -> str:
        if not isinstance(value, str) or not value.strip():
            raise ConfigError(
                f"{field}: expected a non-empty string, got {value!r}", fields=[field]
            )
        if self.name and not _NAME_RE.fullmatch(value):
            raise ConfigError(
                f"{field} = {value!r}: allowed are 1 to 64 letters, digits, '_', '-' and '.', "
                "starting with a letter or digit (it becomes part of the output folder's name)",
                fields=[field],
            )
        return value


_NAME_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.\-]{0,63}")


@dataclass(frozen=True)
class Flag:
    required: bool = False
    default: bool = False

    def check(self, value: Any, field: str) -> bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{field}: expected true or false, got {value!r}", fields=[field])
        return value


@dataclass(frozen=True)
class WholeTurns:
    """``target.whole_turns``: which angle targets are taken literally (q_r + 2 pi k is then
    another target, not the same posture): ``true`` (every angle: theta and the revolute
    joints), ``false``, one angle's name or a list of names. Resolves to the list of names in
    coordinate order (``[]`` for none)."""

    angles: tuple[str, ...]
    coordinates: tuple[str, ...]
    system: str
    required: bool = False
    default: None = None

    def check(self, value: Any, field: str) -> list[str]:
        if isinstance(value, bool):
            if value and not self.angles:
                raise ConfigError(
                    f"{field}: {self.system} has no angle coordinates "
                    f"({', '.join(self.coordinates)}): its targets are always taken literally; "
                    "remove the key",
                    fields=[field],
                )
            return list(self.angles) if value else []
        names = [value] if isinstance(value, str) else value
        if not isinstance(names, list | tuple) or not all(isinstance(n, str) for n in names):
            raise ConfigError(
                f"{field}: expected true, false or a list of angle coordinates (allowed: "
                f"{', '.join(self.angles) or 'none'}), got {value!r}",
                fields=[field],
            )
        for name in names:
            if name not in self.angles:
                what = (
                    "not an angle (a length has no whole turns)"
                    if name in self.coordinates
                    else f"not a coordinate of {self.system}" + did_you_mean(name, self.coordinates)
                )
                raise ConfigError(
                    f"{field}: {name!r} is {what}; allowed: true, false or a list of "
                    f"{', '.join(self.angles) or '(no angles)'}",
                    fields=[field],
                )
        return [c for c in self.angles if c in names]


def show_key(key: Any) -> str:
    """A key as written in messages: plain if it is a simple name, else quoted (newlines...)."""
    text = str(key)
    return text if re.fullmatch(r"[A-Za-z0-9_]+", text) else repr(key)


def refuse_unknown_keys(
    raw: Mapping[Any, Any], allowed: Any, section: str, *, kind: str = "key", quote: bool = False
) -> None:
    """A key of ``section`` outside ``allowed`` (names) is refused, with a "did you mean".

    ``section`` "" names the key alone (a document's top level); ``kind`` is what the message
    calls it ("top-level key"); ``quote`` names it as a repr after the section (``spec: 'x'``).
    """
    for key in raw:
        if key not in allowed:
            if quote:
                name, field = f"{section}: {key!r}", str(key)
            elif section:
                name, field = f"{section}.{show_key(key)}", f"{section}.{key}"
            else:
                name, field = show_key(key), str(key)
            raise ConfigError(
                f"{name}: unknown {kind}{did_you_mean(str(key), allowed)}; "
                f"allowed keys: {', '.join(allowed) or '(none)'}",
                fields=[field],
            )


def check_section(
    raw: Any, spec: Mapping[str, Any], section: str, *, allow_missing: bool = False
) -> dict[str, Any]:
    if raw is None:
        raw = {}
    if not isinstance(raw, Mapping):
        raise ConfigError(
            f"{section}: expected a mapping of keys to values, got {type(raw).__name__} {raw!r}",
            fields=[section],
        )
    refuse_unknown_keys(raw, spec, section)
    out: dict[str, Any] = {}
    for key, field_spec in spec.items():
        name = f"{section}.{key}"
        if key in raw:
            out[key] = field_spec.check(raw[key], name)
        elif field_spec.required and not allow_missing:
            extra = f" (allowed {field_spec.describe()})" if isinstance(field_spec, Num) else ""
            raise ConfigError(f"{name}: required field is missing{extra}", fields=[name])
        elif field_spec.default is not None:
            # through check, so that a resolved config validates to itself (30.0 -> 30)
            out[key] = field_spec.check(field_spec.default, name)
    return out
