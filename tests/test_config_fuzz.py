"""Property tests: random and mutated configs give a ConfigError or a valid config, nothing else;
valid ones run to a result (ok, failed or interrupted), never to another exception."""

from __future__ import annotations

import copy
import math

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from vcc_mj import robots
from vcc_mj.config import (
    SCHEDULE_SPEC,
    SIMULATION_SPEC,
    TOP_SPEC,
    apply_overrides,
    bundled_config_names,
    read_raw_config,
    read_yaml,
    validate,
)
from vcc_mj.errors import ConfigError
from vcc_mj.simulation import simulate_reduced

BASES = {name: read_raw_config(name)[0] for name in bundled_config_names()}
#: the VCC posture runs among them: planar robots (a spatial one runs by sim.spatial) and no
#: gait config (it has no initial, target, gains: it hops)
VCC_BASES = {
    name: raw
    for name, raw in BASES.items()
    if "gait" not in raw and robots.get(raw["system"]).base_kind is robots.BaseKind.PLANAR
}

FUZZ = settings(
    max_examples=150,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(10**400), max_value=10**400),
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=-10, max_value=10),
    st.text(max_size=12),
    st.sampled_from(["pi", "-0.65*pi", "pi/0", "2**2000", "(-1)**0.5", "1e999", "x", "", "[]"]),
)
values = st.recursive(
    scalars,
    lambda inner: (
        st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=6), inner, max_size=3)
    ),
    max_leaves=6,
)
key_names = st.one_of(
    st.sampled_from(list(TOP_SPEC)),
    st.sampled_from(["M", "J", "r", "m1", "m2", "l1", "l2", "d", "psi1", "theta", "l", "q2"]),
    st.sampled_from(list(SCHEDULE_SPEC) + list(SIMULATION_SPEC) + ["lambda1", "lambda2"]),
    st.text(max_size=8),
)


def paths(cfg: dict) -> list[tuple[str, ...]]:
    out = []
    for k, v in cfg.items():
        out.append((k,))
        if isinstance(v, dict):
            out += [(k, *p) for p in paths(v)]
    return out


@st.composite
def mutated(draw) -> dict:
    """A bundled config with 1-4 random edits: delete, replace, add a key, perturb a number."""
    cfg = copy.deepcopy(BASES[draw(st.sampled_from(sorted(BASES)))])
    for _ in range(draw(st.integers(1, 4))):
        all_paths = paths(cfg)
        if not all_paths:
            break
        path = draw(st.sampled_from(all_paths))
        parent = cfg
        for p in path[:-1]:
            parent = parent[p]
        op = draw(st.sampled_from(["delete", "replace", "add", "scale", "typo"]))
        if op == "delete":
            del parent[path[-1]]
        elif op == "replace":
            parent[path[-1]] = draw(values)
        elif op == "add":
            target = parent[path[-1]] if isinstance(parent[path[-1]], dict) else parent
            target[draw(key_names)] = draw(values)
        elif op == "scale" and isinstance(parent[path[-1]], float):
            parent[path[-1]] = parent[path[-1]] * draw(st.floats(-3, 3, allow_nan=False))
        elif op == "typo":
            key = path[-1]
            parent[str(key)[:-1] + draw(st.text(max_size=1))] = parent.pop(key)
    return cfg


def validate_or_config_error(raw):
    try:
        cfg = validate(raw)
    except ConfigError as exc:
        assert str(exc) and "\n" not in str(exc)
        return None
    again = validate(cfg.to_dict())  # a resolved config is valid and resolves to itself
    assert again.raw == cfg.raw and again.hash() == cfg.hash()
    return cfg


@FUZZ
@given(mutated())
def test_mutated_configs_validate_or_raise_config_error(raw):
    validate_or_config_error(raw)


@FUZZ
@given(st.dictionaries(key_names, values, max_size=6))
def test_random_mappings_validate_or_raise_config_error(raw):
    validate_or_config_error(raw)


@settings(max_examples=100, deadline=None)
@given(st.text(max_size=80))
def test_random_yaml_text_parses_or_raises_config_error(text):
    try:
        raw = read_yaml(text)
    except ConfigError:
        return
    validate_or_config_error(raw)


@settings(max_examples=100, deadline=None)
@given(
    st.sampled_from(sorted(BASES)),
    st.lists(
        st.tuples(
            st.lists(key_names, min_size=0, max_size=3).map(".".join),
            st.text(max_size=10),
        ).map(lambda kv: f"{kv[0]}={kv[1]}")
        | st.text(max_size=10),
        max_size=3,
    ),
)
def test_random_overrides_validate_or_raise_config_error(name, overrides):
    try:
        raw = apply_overrides(BASES[name], overrides)
    except ConfigError:
        return
    validate_or_config_error(raw)


# ---- valid configs run -------------------------------------------------------------------------
#: integrator steps after which a fuzzed run is cut short (as Ctrl-C would), to keep the test fast
MAX_STEPS = 150


class _StepBudget:
    def __init__(self) -> None:
        self.n = 0

    def __call__(self, t: float) -> None:
        self.n += 1
        if self.n > MAX_STEPS:
            raise KeyboardInterrupt


@st.composite
def valid_numeric_variants(draw) -> dict:
    """A bundled config with its numbers perturbed by factors of up to 10 either way (and signs
    of the angles flipped): mostly valid, some singular."""
    cfg = copy.deepcopy(VCC_BASES[draw(st.sampled_from(sorted(VCC_BASES)))])
    factor = st.floats(0.1, 10.0)
    for sec in ("params", "gains"):
        for k in list(cfg.get(sec, {})):
            v = cfg[sec][k]
            if isinstance(v, int | float):
                cfg[sec][k] = float(v) * draw(factor)
    for sec in ("initial", "target"):
        for k in list(cfg[sec]):
            cfg[sec][k] = draw(st.floats(-math.pi, math.pi))
            if k == "l":
                cfg[sec][k] = abs(cfg[sec][k])
    cfg["simulation"] = {**cfg["simulation"], "T": 0.3, "output_dt": 0.01}
    cfg["schedule"] = {**cfg["schedule"], "Ts": draw(st.floats(0.01, 0.3))}
    return cfg


@settings(max_examples=12, deadline=None)
@given(valid_numeric_variants())
def test_valid_fuzzed_configs_run_to_a_result(raw):
    cfg = validate_or_config_error(raw)
    if cfg is None:
        return
    res = simulate_reduced(cfg, progress=_StepBudget(), progress_every=0.0)
    assert res.status in ("converged", "not_converged", "failed", "interrupted")
    assert len(res.t) >= 1 and res.t[0] == 0.0
    assert np.all(np.diff(res.t) >= 0)
    if res.status == "failed":
        assert res.reason in ("singular_P2", "non_finite", "integration_failed") and res.message
    res.metrics()  # summarising never raises either
