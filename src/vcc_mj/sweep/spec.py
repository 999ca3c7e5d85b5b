"""A sweep spec (YAML) read into typed values: the base scenario, the model, and the points.

A spec::

    base: space_robot            # a bundled scenario name or a config path
    model: mujoco                # reduced | mujoco
    grid:                        # full factorial, first key slowest
      initial.psi1: {linspace: [-3.0, 3.0, 60]}
      initial.psi2: [-1.0, 0.0, 1.0]
    random:                      # optional: n draws, each combined with every grid point
      n: 20
      seed: 1
      gains.lambda2: {uniform: [3.0, 8.0]}
    overrides: [simulation.T=2]  # optional: --set KEY=VALUE applied to the base first
    chunk_size: 100              # optional: runs per task (one batch simulation each)

Every point becomes a whole config (base, overrides, then the point's values), validated as
``vcc-mj run --set`` would validate it, before anything runs; a mistake names the spec's field.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..config import (
    Config,
    apply_overrides,
    bundled_file,
    bundled_names,
    parse_number,
    read_raw_config,
    read_yaml,
    refuse_unknown_keys,
    validate,
    validate_variant,
)
from ..errors import ConfigError, did_you_mean
from ..sim.kinds import MODELS

#: the package whose data are the bundled specs (specs/*.yaml of the repository)
SPECS_PACKAGE = "vcc_mj.assets_specs"
SPEC_KEYS = ("base", "model", "grid", "random", "overrides", "chunk_size", "description")
#: at most this many runs in one sweep (a guard against a typo such as linspace n = 1e9)
MAX_RUNS = 10_000_000
DEFAULT_CHUNK = 100


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep: ``keys`` swept (dotted names), ``points`` one mapping per run."""

    base: str
    model: str
    overrides: tuple[str, ...]
    keys: tuple[str, ...]
    points: tuple[dict[str, Any], ...]
    chunk_size: int = DEFAULT_CHUNK
    raw: dict[str, Any] = field(default_factory=dict)
    #: the hash, computed at its first use (a sweep asks for it at every chunk it writes); not
    #: an argument, so that ``dataclasses.replace`` gives the new spec a cache of its own
    _hash: dict[str, str] = field(default_factory=dict, init=False, compare=False, repr=False)

    def __len__(self) -> int:
        return len(self.points)

    def hash(self) -> str:
        """SHA-256 of what decides the rows: base config, model, overrides, points, chunking
        (of the base config as this spec first read it)."""
        if "sha256" not in self._hash:
            self._hash["sha256"] = self._compute_hash()
        return self._hash["sha256"]

    def _compute_hash(self) -> str:
        blob = json.dumps(
            {
                "base": self.base_raw(),
                "model": self.model,
                "overrides": list(self.overrides),
                "points": [[p[k] for k in self.keys] for p in self.points],
                "keys": list(self.keys),
                "chunk_size": self.chunk_size,
            },
            sort_keys=True,
            default=repr,
        ).encode()
        return hashlib.sha256(blob).hexdigest()

    def base_raw(self) -> Any:
        raw, _, _ = read_raw_config(self.base)
        return raw

    def configs(self) -> list[Config]:
        """The validated config of every point (raises :class:`ConfigError` naming the point)."""
        raw0 = apply_overrides(self.base_raw(), self.overrides)
        try:
            cfg0 = validate(raw0)
        except ConfigError as exc:
            raise ConfigError(f"sweep base {self.base!r} with overrides: {exc}") from None
        out = []
        for i, point in enumerate(self.points):
            # the base shared but for the sections on the swept keys' paths, which are copied
            # (a deep copy of the whole config per point cost more than validating it)
            raw = dict(raw0)
            copied: set[int] = set()
            for key, value in point.items():
                set_dotted(raw, key, value, copied)
            try:
                out.append(validate_variant(cfg0, raw, {k.split(".")[0] for k in point}))
            except ConfigError as exc:
                where = ", ".join(f"{k} = {v!r}" for k, v in point.items())
                raise ConfigError(f"sweep point {i} ({where}): {exc}", fields=exc.fields) from None
        return out


def set_dotted(raw: dict[str, Any], key: str, value: Any, copied: set[int] | None = None) -> None:
    """``raw[a][b][c] = value`` for ``key = "a.b.c"`` (sections made where missing).

    With ``copied`` (the ids of the sections this mapping owns already), every section on the
    path not in it is replaced by a copy first (its id added): ``raw``, a shallow copy of a
    shared mapping, is changed without changing what it shares.
    """
    parts = key.split(".")
    node = raw
    for i, part in enumerate(parts[:-1]):
        child = node.get(part)
        if child is None:
            child = node[part] = {}
        if not isinstance(child, dict):
            raise ConfigError(
                f"{key}: {'.'.join(parts[: i + 1])} is a value, not a section", fields=[key]
            )
        if copied is not None and id(child) not in copied:
            child = node[part] = dict(child)
            copied.add(id(child))
        node = child
    node[parts[-1]] = value


def _values(key: str, spec: Any) -> list[Any]:
    """The values of one grid key: a list, or ``{linspace: [a, b, n]}``."""
    field_ = f"grid.{key}"
    if isinstance(spec, Mapping):
        if set(spec) != {"linspace"}:
            raise ConfigError(
                f"{field_}: expected a list of values or {{linspace: [a, b, n]}}, got the keys "
                f"{sorted(map(str, spec))}",
                fields=[field_],
            )
        arg = spec["linspace"]
        if not isinstance(arg, Sequence) or isinstance(arg, str) or len(arg) != 3:
            raise ConfigError(
                f"{field_}.linspace: expected [a, b, n] (start, stop, number of values), got "
                f"{arg!r}",
                fields=[field_],
            )
        a = parse_number(arg[0], f"{field_}.linspace[0]")
        b = parse_number(arg[1], f"{field_}.linspace[1]")
        n = parse_number(arg[2], f"{field_}.linspace[2]")
        if n != int(n) or not 1 <= n <= MAX_RUNS:
            raise ConfigError(
                f"{field_}.linspace[2] = {arg[2]!r}: the number of values must be a whole "
                f"number from 1 to {MAX_RUNS}",
                fields=[field_],
            )
        return [float(v) for v in np.linspace(a, b, int(n))]
    if isinstance(spec, Sequence) and not isinstance(spec, str):
        if not spec:
            raise ConfigError(f"{field_}: the list of values is empty", fields=[field_])
        return [_plain(v, f"{field_}[{i}]") for i, v in enumerate(spec)]
    raise ConfigError(
        f"{field_}: expected a list of values or {{linspace: [a, b, n]}}, got "
        f"{type(spec).__name__} {spec!r}",
        fields=[field_],
    )


def _plain(value: Any, field_: str) -> Any:
    """A number (expressions of pi allowed), a string or a bool: what a config value can be."""
    if isinstance(value, bool) or value is None:
        return value
    if isinstance(value, int | float):
        return parse_number(value, field_)
    if isinstance(value, str):
        try:
            return parse_number(value, field_)
        except ConfigError:
            return value  # a word such as a schedule kind; the config validates it
    raise ConfigError(
        f"{field_}: expected a number or a word, got {type(value).__name__} {value!r}",
        fields=[field_],
    )


def _check_key(key: Any, section: str) -> str:
    if not isinstance(key, str) or not key or any(not p for p in key.split(".")):
        raise ConfigError(
            f"{section}: {key!r} is not a dotted config key such as initial.psi1",
            fields=[section],
        )
    return key


def _random(spec: Any) -> tuple[list[str], list[dict[str, float]]]:
    if not isinstance(spec, Mapping):
        raise ConfigError(
            f"random: expected a mapping (n, seed, KEY: {{uniform: [a, b]}}), got {spec!r}",
            fields=["random"],
        )
    if "n" not in spec:
        raise ConfigError(
            "random.n: required field is missing (number of draws)", fields=["random.n"]
        )
    n = parse_number(spec["n"], "random.n")
    if n != int(n) or not 1 <= n <= MAX_RUNS:
        raise ConfigError(
            f"random.n = {spec['n']!r}: allowed a whole number from 1 to {MAX_RUNS}",
            fields=["random.n"],
        )
    seed = parse_number(spec.get("seed", 0), "random.seed")
    if seed != int(seed) or seed < 0:
        raise ConfigError(
            f"random.seed = {spec.get('seed')!r}: allowed a whole number >= 0",
            fields=["random.seed"],
        )
    keys, bounds = [], []
    for key, dist in spec.items():
        if key in ("n", "seed"):
            continue
        key = _check_key(key, "random")
        f = f"random.{key}"
        if not isinstance(dist, Mapping) or set(dist) != {"uniform"}:
            raise ConfigError(f"{f}: expected {{uniform: [a, b]}}, got {dist!r}", fields=[f])
        ab = dist["uniform"]
        if not isinstance(ab, Sequence) or isinstance(ab, str) or len(ab) != 2:
            raise ConfigError(f"{f}.uniform: expected [a, b], got {ab!r}", fields=[f])
        a, b = parse_number(ab[0], f"{f}.uniform[0]"), parse_number(ab[1], f"{f}.uniform[1]")
        if not a <= b:
            raise ConfigError(f"{f}.uniform: [a, b] needs a <= b, got {ab!r}", fields=[f])
        keys.append(key)
        bounds.append((a, b))
    if not keys:
        raise ConfigError("random: give at least one KEY: {uniform: [a, b]}", fields=["random"])
    rng = np.random.default_rng(int(seed))
    draws = rng.uniform([a for a, _ in bounds], [b for _, b in bounds], size=(int(n), len(keys)))
    return keys, [dict(zip(keys, map(float, row), strict=True)) for row in draws]


def parse_spec(doc: Any, source: str = "spec") -> SweepSpec:
    """Validate a spec mapping (see the module docstring)."""
    if not isinstance(doc, Mapping):
        raise ConfigError(f"{source}: expected a mapping with base, model and grid or random")
    refuse_unknown_keys(doc, SPEC_KEYS, source, quote=True)
    base = doc.get("base")
    if not isinstance(base, str) or not base.strip():
        raise ConfigError(
            f"base: expected a bundled scenario name or a config path, got {base!r}",
            fields=["base"],
        )
    if not Path(base).exists() and Path(source).parent.joinpath(base).exists():
        base = str(Path(source).parent / base)  # a path relative to the spec file
    model = doc.get("model", "reduced")
    if model not in MODELS:
        raise ConfigError(
            f"model = {model!r} is not allowed: choose one of {', '.join(MODELS)}",
            fields=["model"],
        )
    ov = doc.get("overrides", []) or []
    if not isinstance(ov, Sequence) or isinstance(ov, str):
        raise ConfigError(
            f"overrides: expected a list of KEY=VALUE, got {ov!r}", fields=["overrides"]
        )
    for i, item in enumerate(ov):
        if not isinstance(item, str) or "=" not in item:
            raise ConfigError(
                f"overrides[{i}] = {item!r}: expected KEY=VALUE, e.g. simulation.T=2",
                fields=["overrides"],
            )
    chunk = parse_number(doc.get("chunk_size", DEFAULT_CHUNK), "chunk_size")
    if chunk != int(chunk) or not 1 <= chunk <= 100_000:
        raise ConfigError(
            f"chunk_size = {doc.get('chunk_size')!r}: allowed a whole number from 1 to 100000",
            fields=["chunk_size"],
        )
    grid = doc.get("grid") or {}
    if not isinstance(grid, Mapping):
        raise ConfigError(f"grid: expected a mapping KEY: values, got {grid!r}", fields=["grid"])
    gkeys = [_check_key(k, "grid") for k in grid]
    gvalues = [_values(k, grid[k]) for k in gkeys]
    rkeys, draws = _random(doc["random"]) if doc.get("random") is not None else ([], [{}])
    both = set(gkeys) & set(rkeys)
    if both:
        k = sorted(both)[0]
        raise ConfigError(f"{k}: swept both in grid and in random", fields=[f"grid.{k}"])
    if not gkeys and not rkeys:
        raise ConfigError("grid: give grid or random (nothing is swept)", fields=["grid"])
    n = int(np.prod([len(v) for v in gvalues])) * len(draws)
    if n > MAX_RUNS:
        raise ConfigError(
            f"grid x random gives {n} runs: allowed at most {MAX_RUNS}", fields=["grid"]
        )
    points = tuple(
        {**dict(zip(gkeys, combo, strict=True)), **draw}
        for combo in itertools.product(*gvalues)
        for draw in draws
    )
    return SweepSpec(
        base=base,
        model=model,
        overrides=tuple(ov),
        keys=(*gkeys, *rkeys),
        points=points,
        chunk_size=int(chunk),
        raw=dict(doc),
    )


def bundled_spec_names() -> list[str]:
    """The sweep specs shipped with the package (``vcc-mj sweep NAME``)."""
    return bundled_names(SPECS_PACKAGE)


def load_spec(path: str | Path) -> SweepSpec:
    """Read and validate a sweep spec: a YAML file, or the name of a bundled spec
    (``space_roa``: specs/space_roa.yaml of the repository, shipped with the package)."""
    p = Path(path)
    if not p.exists() and bundled_file(SPECS_PACKAGE, str(path)).is_file():
        p = bundled_file(SPECS_PACKAGE, str(path))
    if not p.is_file():
        names = bundled_spec_names()
        hint = "" if p.exists() else did_you_mean(Path(str(path)).stem, names)
        raise ConfigError(
            f"sweep spec {str(path)!r}: no such file, and no bundled spec of that name{hint}; "
            f"bundled: {', '.join(names)}"
        )
    try:
        text = p.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{p}: cannot read: {exc}") from None
    try:
        return parse_spec(read_yaml(text, str(p)), str(p))
    except ConfigError as exc:
        if str(exc).startswith(str(p)):
            raise
        raise ConfigError(f"{p}: {exc}", fields=exc.fields) from None


__all__ = ["SweepSpec", "bundled_spec_names", "load_spec", "parse_spec", "set_dotted"]
