"""Config files: YAML reading with line numbers, the bundled configs, dotted ``--set``
overrides and :func:`load_config`."""

from __future__ import annotations

import copy
import json
import re
from collections.abc import Iterable, Mapping
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from ..errors import ConfigError, did_you_mean
from .validation import Config, validate


# --------------------------------------------------------------------------------------------
def bundled_file(package: str, name: str) -> Path:
    """Path of a YAML file shipped as data of ``package`` (``NAME`` or ``NAME.yaml``); it may
    not exist."""
    fname = name if name.endswith(".yaml") else f"{name}.yaml"
    return Path(str(resources.files(package).joinpath(fname)))


def bundled_names(package: str) -> list[str]:
    """The names of the YAML files shipped as data of ``package``."""
    root = resources.files(package)
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".yaml"))


def bundled_config(name: str) -> Path:
    """Path of a config shipped with the package (``space_robot`` or ``space_robot.yaml``)."""
    return bundled_file("vcc_mj.assets_configs", name)


def bundled_config_names() -> list[str]:
    return bundled_names("vcc_mj.assets_configs")


class _UniqueKeyLoader(yaml.SafeLoader):
    """SafeLoader that refuses a key given twice (PyYAML would silently keep the last)."""


def _construct_mapping(loader: yaml.SafeLoader, node: yaml.MappingNode, deep: bool = False):
    seen: dict[Any, Any] = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        try:
            dup = key in seen
        except TypeError:  # unhashable key: let the base constructor report it
            break
        if dup:
            raise yaml.constructor.ConstructorError(
                "while reading a mapping",
                node.start_mark,
                f"the key {key!r} is given twice",
                key_node.start_mark,
            )
        seen[key] = True
    return loader.construct_mapping(node, deep=deep)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


#: PyYAML's context of a problem inside a bracket or a quote, and what opened it
_UNCLOSED = {
    "while parsing a flow mapping": "the '{'",
    "while parsing a flow sequence": "the '['",
    "while scanning a quoted scalar": "the quote",
}


def _yaml_problem(exc: yaml.YAMLError) -> str:
    """One line: where (line, column) and what, without PyYAML's "<unicode string>"."""
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None) or str(exc)
    context = getattr(exc, "context", None)
    opened = getattr(exc, "context_mark", None)
    if opened is not None and mark is not None and context in _UNCLOSED:
        # a bracket or quote left open is reported where the parser gave up, often lines
        # later: point at the line that opened it
        return (
            f"line {opened.line + 1}, column {opened.column + 1}: {_UNCLOSED[context]} opened "
            f"here is not closed ({problem} at line {mark.line + 1}, column {mark.column + 1})"
        )
    where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
    text = f"{where}{context + ', ' if context else ''}{problem}"
    return " ".join(text.replace('"<unicode string>"', "the file").split())


def _json_no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in pairs:
        if k in out:
            raise ValueError(f"the key {k!r} is given twice")
        out[k] = v
    return out


def read_yaml(text: str, source: str = "config") -> Any:
    """Parse YAML text (JSON if ``source`` ends in .json); a parse problem becomes a
    one-line :class:`ConfigError` naming ``source``, the line and the column."""
    if str(source).lower().endswith(".json"):
        try:
            return json.loads(text, object_pairs_hook=_json_no_duplicates)
        except json.JSONDecodeError as exc:
            raise ConfigError(
                f"{source}: not valid JSON: {exc.msg} (line {exc.lineno}, column {exc.colno})"
            ) from None
        except (ValueError, RecursionError) as exc:
            raise ConfigError(f"{source}: not valid JSON: {exc}") from None
    try:
        return yaml.load(text, Loader=_UniqueKeyLoader)  # a SafeLoader subclass
    except yaml.YAMLError as exc:
        raise ConfigError(f"{source}: not valid YAML: {_yaml_problem(exc)}") from None
    except RecursionError:
        raise ConfigError(f"{source}: not valid YAML: nested too deeply") from None


def is_metrics_document(doc: Any) -> bool:
    """A metrics.json written by :func:`vcc_mj.runner.run` (it carries the resolved config)."""
    return (
        isinstance(doc, Mapping)
        and isinstance(doc.get("config"), Mapping)
        and ("config_hash" in doc or "provenance" in doc)
    )


def read_raw_config(path: str | Path) -> tuple[dict[str, Any] | Any, Path, dict[str, Any] | None]:
    """The raw config mapping of a YAML file, a bundled scenario name or a saved metrics.json.

    Returns
    -------
    raw, path, metrics
        the unvalidated mapping, the file it came from, and the metrics document when the file
        was a metrics.json (so that ``vcc-mj run runs/.../metrics.json`` reruns it), else None.
    """
    p = Path(path)
    if not p.exists():
        alt = bundled_config(str(path))
        if alt.exists():
            p = alt
        else:
            names = bundled_config_names()
            hint = did_you_mean(Path(str(path)).stem, names)
            raise ConfigError(
                f"config {str(path)!r}: no such file, and no bundled scenario of that name{hint}; "
                f"bundled: {', '.join(names)}"
            )
    if p.is_dir():
        raise ConfigError(f"config {str(p)!r} is a folder; give a YAML file or a metrics.json")
    try:
        text = p.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{p}: cannot read: {exc}") from None
    doc = read_yaml(text, str(p))
    if is_metrics_document(doc):
        return copy.deepcopy(dict(doc["config"])), p, dict(doc)
    return doc, p, None


def override_is_about(item: str, fields: Iterable[str]) -> bool:
    """Whether the override ``KEY=VALUE`` is, holds or lies inside one of the config
    ``fields`` (dotted names) that an error is about."""
    key = item.partition("=")[0].strip()
    return any(key == f or f.startswith(key + ".") or key.startswith(f + ".") for f in fields)


def _culprits(exc: ConfigError, overrides: list[str]) -> list[str]:
    """The overrides an error is about (all of them if it names none)."""
    return [item for item in overrides if override_is_about(item, exc.fields)] or overrides


def load_config(path: str | Path, overrides: Iterable[str] = ()) -> Config:
    """Read, override and validate a YAML config.

    ``path`` is a file, the name of a bundled config (``vcc-mj run space_robot``), or a
    metrics.json of an earlier run (its ``config`` is rerun). Errors in overrides name the
    override (``--set gains.lambda2=...``).
    """
    raw, p, metrics = read_raw_config(path)
    overrides = list(overrides)
    if isinstance(raw, Mapping) and "scenario" not in raw and metrics is None:
        # a file without a scenario: named after the file (mine.yaml -> mine), not its system
        name = re.sub(r"[^A-Za-z0-9_.-]", "_", p.stem).lstrip("_.-")
        raw = {"scenario": name or "scenario", **raw}
    try:
        base = validate(raw)  # errors here are errors of the file
    except ConfigError as exc:
        where = f"{p} (the config saved in this metrics.json)" if metrics else str(p)
        raise ConfigError(f"{where}: {exc}", fields=exc.fields) from None
    if not overrides:
        return base
    try:
        return base.with_overrides(overrides)
    except ConfigError as exc:
        if str(exc).startswith("--set "):
            raise
        names = " ".join(f"--set {item}" for item in _culprits(exc, overrides))
        raise ConfigError(f"{names}: {exc}", fields=exc.fields) from None
