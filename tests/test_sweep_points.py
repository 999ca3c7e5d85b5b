"""A sweep's points validated from a shared base (``validate_variant``) are exactly what a full
validation of each point gives: the same config, the same notes, the same error."""

from __future__ import annotations

import copy

import pytest

from vcc_mj.config import apply_overrides, read_raw_config, validate, validate_variant
from vcc_mj.errors import ConfigError
from vcc_mj.sweep import parse_spec
from vcc_mj.sweep.spec import set_dotted


def _base(name: str = "space_robot", *overrides: str) -> dict:
    doc, _, _ = read_raw_config(name)
    return apply_overrides(copy.deepcopy(doc), overrides)


def _variant(raw0: dict, point: dict) -> dict:
    raw = dict(raw0)
    copied: set[int] = set()
    for key, value in point.items():
        set_dotted(raw, key, value, copied)
    return raw


def _full(raw0: dict, point: dict) -> dict:
    raw = copy.deepcopy(raw0)
    for key, value in point.items():
        set_dotted(raw, key, value)
    return raw


POINTS = [
    {"initial.psi1": 0.3, "initial.psi2": -1.0},
    {"gains.lambda2": 7.5, "initial.theta": "0.1*pi"},
    {"schedule.Ts": 0.25, "simulation.T": 2.0},
    {"schedule.kind": "event", "schedule.Ts": 0.3},  # Ts ignored by event: a note
    {"params.m1": 2.0, "target.theta": 0.2},
    {"mujoco.kv": 300.0, "tolerance.theta": 1e-3},
]

BAD = [
    ({"gains.lambda2": 2.0}, "P1"),  # below lambda1
    ({"schedule.Ts": 9.0}, "beyond simulation.T"),
    ({"initial.psi1": "-0.45*pi"}, "H(q0)"),  # at the control constraint, no departure
    ({"initial.psi1": "x"}, "initial.psi1"),
    ({"simulation.T": -1.0}, "simulation.T"),
    ({"gains.lambdaX": 1.0}, "unknown"),
]


@pytest.mark.parametrize("point", POINTS)
def test_a_variant_validates_to_the_full_validation_of_the_point(point):
    raw0 = _base()
    base = validate(raw0)
    before = copy.deepcopy(raw0)
    raw = _variant(raw0, point)
    got = validate_variant(base, raw, {k.split(".")[0] for k in point})
    want = validate(_full(raw0, point))
    assert got == want and got.notes == want.notes
    assert bool(got.notes) == ("schedule.kind" in point)  # event ignores Ts: noted
    assert got.hash() == want.hash()
    assert raw0 == before  # the shared base was not edited through the variant


@pytest.mark.parametrize(("point", "fragment"), BAD)
def test_a_bad_variant_is_refused_with_the_full_validations_message(point, fragment):
    raw0 = _base()
    base = validate(raw0)
    with pytest.raises(ConfigError) as full:
        validate(_full(raw0, point))
    with pytest.raises(ConfigError) as variant:
        validate_variant(base, _variant(raw0, point), {k.split(".")[0] for k in point})
    assert str(variant.value) == str(full.value) and fragment in str(full.value)
    assert variant.value.fields == full.value.fields


def test_a_variant_of_the_robot_itself_is_validated_in_full():
    """Changing ``system`` changes how every section reads: no section is taken from the base
    (the hopping robot's sections under the space robot's base are refused as a full
    validation refuses them)."""
    raw0 = _base()
    base = validate(raw0)
    raw = _variant(raw0, {"system": "hopping_robot"})
    with pytest.raises(ConfigError) as full:
        validate(_full(raw0, {"system": "hopping_robot"}))
    with pytest.raises(ConfigError) as variant:
        validate_variant(base, raw, {"system"})
    assert str(variant.value) == str(full.value)


def test_a_specs_configs_equal_each_points_full_validation():
    spec = parse_spec(
        {
            "base": "space_robot",
            "overrides": ["schedule.depart=true"],
            "grid": {
                "initial.psi1": [-1.0, "-0.45*pi"],  # the second at H = 0: the departure first
                "gains.lambda2": [5.0, 8.0],
                "schedule.Ts": [0.3, 0.6],
            },
        }
    )
    raw0 = apply_overrides(spec.base_raw(), spec.overrides)
    for cfg, point in zip(spec.configs(), spec.points, strict=True):
        want = validate(_full(raw0, point))
        assert cfg == want and cfg.notes == want.notes


def test_a_spec_made_from_another_has_its_own_hash():
    """The hash is cached per spec: a spec replaced from another (fewer points) is hashed anew."""
    import dataclasses

    full = parse_spec({"base": "space_robot", "grid": {"initial.psi2": [0.1, 0.2, 0.3]}})
    h = full.hash()
    part = dataclasses.replace(full, points=full.points[:2])
    assert part.hash() != h and full.hash() == h
