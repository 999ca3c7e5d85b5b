"""Config validation at load time: every bad input is refused with the field, value and range."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from vcc_mj.config import (
    apply_overrides,
    bundled_config_names,
    load_config,
    read_raw_config,
    validate,
)
from vcc_mj.core.systems import HoppingRobot, SpaceRobot
from vcc_mj.errors import ClosedFormError, ConfigError


def raw(name: str) -> dict:
    """The unvalidated mapping of a bundled config."""
    doc, _, _ = read_raw_config(name)
    return copy.deepcopy(doc)


def refused(cfg: dict, *fragments: str) -> str:
    """Validate, expect a ConfigError whose message contains every fragment."""
    with pytest.raises(ConfigError) as info:
        validate(cfg)
    msg = str(info.value)
    for frag in fragments:
        assert frag in msg, f"{frag!r} not in {msg!r}"
    assert "\n" not in msg  # one paragraph
    return msg


def with_(name: str, *overrides: str) -> dict:
    return apply_overrides(raw(name), overrides)


# ---------------------------------------------------------------------------------------------
def test_bundled_configs_are_valid_and_resolve_to_themselves():
    for name in bundled_config_names():
        cfg = load_config(name)
        again = validate(cfg.to_dict())
        assert again.raw == cfg.raw
        assert again.hash() == cfg.hash()


def test_unknown_top_level_key_says_did_you_mean():
    cfg = raw("space_robot")
    cfg["gain"] = cfg.pop("gains")
    refused(cfg, "gain: unknown top-level key", "did you mean 'gains'")


def test_unknown_section_key_says_did_you_mean():
    refused(with_("space_robot", "gains.lamda2=6"), "gains.lamda2", "did you mean 'lambda2'")


def test_unknown_param_lists_allowed_keys():
    refused(
        with_("hopping_robot", "params.mass=1"),
        "params.mass: unknown key",
        "allowed keys: M, J, r, m1, m2, d",
    )


@pytest.mark.parametrize(
    "override, fragments",
    [
        ("gains.lambda1=fast", ("gains.lambda1", "'fast'", "allowed: > 0 and <= 10000 [1/s]")),
        ("gains.lambda1=true", ("gains.lambda1", "boolean", "allowed: > 0")),
        ("params.M=[1, 2]", ("params.M", "list", "allowed: > 0 and <= 1e+09 [kg]")),
        ("gains=3", ("gains: expected a mapping", "3")),
        (
            "system=space",
            ("system = 'space'", "chained_form, hopping_robot, hopping_robot_foot, space_robot"),
        ),
        ("schedule.kind=fixd", ("schedule.kind = 'fixd'", "did you mean 'fixed'")),
        ("schedule.depart=1", ("schedule.depart: expected true or false", "1")),
        ("video.fps=29.5", ("video.fps = 29.5 must be a whole number",)),
        ("initial.theta=.nan", ("initial.theta: must be finite", "nan")),
    ],
)
def test_wrong_types_name_the_field_value_and_range(override, fragments):
    refused(with_("space_robot", override), *fragments)


@pytest.mark.parametrize(
    "section, key, range_text",
    [
        ("params", "M", "allowed > 0 and <= 1e+09 [kg]"),
        ("gains", "lambda2", "allowed > 0 and <= 10000 [1/s]"),
        ("schedule", "Ts", "allowed > 0 [s]"),
        ("simulation", "T", "allowed > 0 and <= 10000 [s]"),
        ("initial", "theta", "allowed any finite number [rad]"),
        ("target", "psi1", "allowed any finite number [rad]"),
    ],
)
def test_missing_required_field_names_it_and_its_range(section, key, range_text):
    cfg = raw("space_robot")
    del cfg[section][key]
    refused(cfg, f"{section}.{key}: required field is missing", range_text)


def test_missing_system_lists_the_choices():
    cfg = raw("space_robot")
    del cfg["system"]
    refused(cfg, "system: required field is missing", "space_robot")


NON_POSITIVE = [
    # (scenario, field, bad value, range text)
    ("space_robot", "params.M", 0, "> 0 and <= 1e+09 [kg]"),
    ("space_robot", "params.m1", -3, "> 0 and <= 1e+09 [kg]"),
    ("space_robot", "params.m2", 0, "> 0 and <= 1e+09 [kg]"),
    ("space_robot", "params.J", 0, "> 0 and <= 1e+12 [kg m^2]"),
    ("space_robot", "params.l1", 0, "> 0 and <= 10000 [m]"),
    ("space_robot", "params.l2", -0.35, "> 0 and <= 10000 [m]"),
    ("space_robot", "params.r", -0.18, ">= 0 and <= 10000 [m]"),
    ("hopping_robot", "params.m1", 0, "> 0 and <= 1e+09 [kg]"),
    ("hopping_robot", "params.d", 0, "> 0 and <= 10000 [m]"),
    ("hopping_robot", "params.r", -1, ">= 0 and <= 10000 [m]"),
    ("hopping_robot", "initial.l", -0.1, ">= 0 [m]"),
    ("space_robot", "gains.lambda1", 0, "> 0 and <= 10000 [1/s]"),
    ("space_robot", "gains.lambda3", -6, "> 0 and <= 10000 [1/s]"),
    ("space_robot", "schedule.Ts", 0, "> 0 [s]"),
    ("space_robot", "simulation.T", -1, "> 0 and <= 10000 [s]"),
    ("space_robot", "simulation.output_dt", 0, "> 0 [s]"),
    ("space_robot", "mujoco.timestep", 0, "> 0 and <= 0.01 [s]"),
    ("space_robot", "mujoco.kv", 0, "> 0"),
    ("space_robot", "mujoco.u_max", -20, "> 0 [rad/s or m/s]"),
    ("space_robot", "mujoco.control_rate", 0, "> 0 and <= 1e+06 [Hz]"),
]


@pytest.mark.parametrize("scenario, field, value, range_text", NON_POSITIVE)
def test_non_positive_physical_and_numerical_values_are_refused(scenario, field, value, range_text):
    refused(
        with_(scenario, f"{field}={value}"),
        f"{field} = {value!r} is out of range",
        f"allowed {range_text}",
    )


def test_r_zero_is_the_papers_trivial_case_and_allowed():
    assert load_config("hopping_robot", ["params.r=0"]).params["r"] == 0.0
    assert load_config("space_robot", ["params.r=0"]).params["r"] == 0.0


@pytest.mark.parametrize("lambda2", [3.0, 2.0])
def test_lambda2_not_above_lambda1_is_refused_with_the_p1_reason(lambda2):
    refused(
        with_("space_robot", "gains.lambda1=3", f"gains.lambda2={lambda2}"),
        f"gains.lambda2 = {lambda2:g} must be greater than gains.lambda1 = 3",
        "P1",
    )


def test_stage1_lambda2_override_obeys_p1_too():
    refused(
        with_("space_robot", "schedule.lambda2_stage1=2"),
        "schedule.lambda2_stage1 = 2 must be greater than gains.lambda1 = 3",
    )


def test_hopping_J_zero_explains_the_closed_form_condition():
    refused(
        with_("hopping_robot", "params.J=0"),
        "params.J = 0 is out of range: allowed > 0 and <= 1e+12 [kg m^2]",
        "alpha > |beta|",
        "alpha - |beta| >= m0 J",
    )


def test_alpha_minus_abs_beta_is_at_least_m0_J(rng):
    """Why J > 0 is the whole closed-form condition: alpha + beta cos(psi) is m0 times an inertia.

    For random positive parameters over six decades and leg lengths l_r in [0, 20 d], the
    hopping robot's alpha - |beta| (eq. 38) and the space robot's W1 - sqrt(W2^2 + W3^2)
    (eq. 52) are never below m0 J (relative tolerance 1e-9).
    """
    for _ in range(300):
        M, J, r, m1, m2, d = 10 ** rng.uniform(-3, 3, 6)
        lr = rng.uniform(0, 20) * d
        hop = HoppingRobot({"M": M, "J": J, "r": r, "m1": m1, "m2": m2, "d": d}, [lr, 0, 0])
        assert hop.alpha - abs(hop.beta) >= hop.m0 * J * (1 - 1e-9)
        M, J, r, m1, m2, l1, l2 = 10 ** rng.uniform(-3, 3, 7)
        psi1r = rng.uniform(-np.pi, np.pi)
        sp = SpaceRobot(
            {"M": M, "J": J, "r": r, "m1": m1, "m2": m2, "l1": l1, "l2": l2}, [psi1r, 0, 0]
        )
        assert sp.W1 - sp.R >= sp.m0 * J * (1 - 1e-9)


def test_a_closed_form_error_from_the_system_names_the_params(monkeypatch):
    """alpha <= |beta| cannot be reached with J > 0 (test above); the wrapper still names params."""
    import dataclasses

    from vcc_mj import robots

    class Broken(HoppingRobot):
        def __init__(self, params, qr):
            raise ClosedFormError("the closed-form first integral (eq. 40) needs alpha > |beta|")

    broken = dataclasses.replace(robots.get("hopping_robot"), system_class=Broken)
    monkeypatch.setitem(robots.REGISTRY, "hopping_robot", broken)
    refused(raw("hopping_robot"), "params (M = 2, J = 0.666667", "needs alpha > |beta|")


@pytest.mark.parametrize(
    "scenario, coordinate, value",
    [
        ("chained_form", "q2", "2.0"),
        ("hopping_robot", "l", "0"),
        ("space_robot", "psi1", "-0.45*pi"),
    ],
)
def test_start_on_the_control_constraint_is_refused_unless_depart(scenario, coordinate, value):
    refused(
        with_(scenario, f"initial.{coordinate}={value}"),
        f"initial.{coordinate} = ",
        "H(q0) = 0 is already at the control constraint",
        "schedule.depart: true",
    )
    cfg = validate(with_(scenario, f"initial.{coordinate}={value}", "schedule.depart=true"))
    assert cfg.schedule["depart"] is True


def test_departure_that_does_not_fit_in_T_is_refused():
    refused(
        with_("chained_form", "initial.q2=2", "schedule.depart=true", "simulation.T=2.1"),
        "simulation.T = 2.1 s is too short",
        "ln(10)/lambda1",
    )


@pytest.mark.parametrize(
    "overrides, fragments",
    [
        (
            ["simulation.T=4", "schedule.Ts=5"],
            ("schedule.Ts = 5 s is beyond simulation.T = 4 s", "0 < Ts <= T"),
        ),
        (["simulation.output_dt=5"], ("simulation.output_dt = 5 s must be <= simulation.T",)),
        (["simulation.output_dt=1e-7"], ("samples: allowed at most 1e+07",)),
        (["simulation.singular_threshold=1"], ("simulation.singular_threshold = 1", "< 1")),
        (
            ["mujoco.timestep=1e-4", "mujoco.control_rate=20000"],
            ("faster than the physics", "<= 1/timestep = 10000 Hz"),
        ),
        (
            ["mujoco.timestep=1e-4", "mujoco.control_rate=3000"],
            ("whole number of physics steps", "3.33333"),
        ),
        (["scenario=../../etc"], ("scenario = '../../etc'", "letters, digits")),
        (["initial.psi1=pi/0"], ("initial.psi1: cannot read 'pi/0'",)),
        (["initial.psi1=(-1)**0.5"], ("not a real number",)),
        (["initial.psi1=2.0**5000"], ("initial.psi1: cannot read",)),
        (["initial.psi1=__import__('os')"], ("initial.psi1: cannot read",)),
        (["initial.psi1=" + "1+" * 150 + "1"], ("longer than 200 characters",)),
        (["params.M=1e308"], ("params.M = '1e308' is out of range", "allowed > 0 and <= 1e+09")),
    ],
)
def test_cross_field_and_expression_rules(overrides, fragments):
    refused(with_("space_robot", *overrides), *fragments)


def test_expressions_of_pi_are_read():
    cfg = load_config("space_robot", ["initial.psi1=-0.65*pi", "initial.theta=pi/6 - 0.1"])
    assert math.isclose(cfg.q0()[0], -0.65 * math.pi)
    assert math.isclose(cfg.q0()[2], math.pi / 6 - 0.1)


# ---- files ------------------------------------------------------------------------------------
def test_duplicate_keys_in_a_file_are_refused(tmp_path):
    text = tmp_path / "x.yaml"
    src = read_raw_config("space_robot")[1].read_text()
    text.write_text(src.replace("  lambda3: 6.0", "  lambda3: 6.0\n  lambda2: 9.0"))
    with pytest.raises(ConfigError, match="the key 'lambda2' is given twice"):
        load_config(text)


def test_empty_and_non_mapping_files_are_refused(tmp_path):
    (tmp_path / "empty.yaml").write_text("")
    with pytest.raises(ConfigError, match="the config is empty"):
        load_config(tmp_path / "empty.yaml")
    (tmp_path / "list.yaml").write_text("- 1\n- 2\n")
    with pytest.raises(ConfigError, match="must be a mapping of sections, got list"):
        load_config(tmp_path / "list.yaml")
    (tmp_path / "bad.yaml").write_text("gains: [1, 2\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_config(tmp_path / "bad.yaml")


def test_missing_file_suggests_a_bundled_scenario():
    with pytest.raises(ConfigError, match="did you mean 'space_robot'"):
        load_config("space_robt")


# ---- --set overrides ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    "overrides, named, fragment",
    [
        (["gains.lambda2=0.5", "simulation.T=5"], "--set gains.lambda2=0.5:", "must be greater"),
        (["simulation.T=5", "gains.lambda1=7"], "--set gains.lambda1=7:", "P1"),
        (["gains.lamda2=6"], "--set gains.lamda2=6:", "did you mean 'lambda2'"),
        (["params.M=-5"], "--set params.M=-5:", "allowed > 0 and <= 1e+09 [kg]"),
        (["gains.lambda2"], "--set 'gains.lambda2'", "expected KEY.PATH=VALUE"),
        (["gains.lambda2.x=1"], "--set 'gains.lambda2.x=1'", "is a value, not a section"),
        (["gains.lambda2=[1"], "--set 'gains.lambda2=[1'", "not valid YAML"),
    ],
)
def test_override_errors_name_the_override(overrides, named, fragment):
    with pytest.raises(ConfigError) as info:
        load_config("space_robot", overrides)
    msg = str(info.value)
    assert msg.startswith(named), msg
    assert fragment in msg
    if len(overrides) > 1:  # only the culprit is named
        innocent = overrides[1] if named.endswith(f"{overrides[0]}:") else overrides[0]
        assert f"--set {innocent}" not in msg


def test_errors_of_the_file_are_not_blamed_on_overrides(tmp_path):
    cfg = raw("space_robot")
    cfg["gains"]["lambda2"] = 1.0
    import yaml

    (tmp_path / "c.yaml").write_text(yaml.safe_dump(cfg))
    with pytest.raises(ConfigError) as info:
        load_config(tmp_path / "c.yaml", ["simulation.T=5"])
    assert str(info.value).startswith(str(tmp_path / "c.yaml"))
    assert "--set" not in str(info.value)
