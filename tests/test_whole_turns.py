"""``target.whole_turns`` (docs/global.md, "Whole turns"): theta_r and revolute joint targets
taken literally, theta_r + 2 pi then being another target; without it the global schedule takes
the cheapest equivalent."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vcc_mj.cli import EXIT_USAGE, main
from vcc_mj.config import load_config, validate
from vcc_mj.core.reorient import nearest_equivalent, plan_path
from vcc_mj.errors import ConfigError
from vcc_mj.scenario import make_system
from vcc_mj.simulation import simulate_reduced

HOPPING, SPACE = "hopping_robot_global", "space_robot_global"
THETA_R = "pi/2+2*pi"


def _travel(res) -> float:
    """Joint path length of a run [m + rad] from its samples."""
    return float(np.sum(np.abs(np.diff(res.q[:, :2], axis=0))))


def test_a_literal_theta_target_turns_the_body_a_whole_extra_turn():
    """Hopping robot, reduced model (DOP853): theta_r = pi/2 + 2 pi with whole turns ends with
    the unwrapped theta within 1e-4 of pi/2 + 2 pi (net winding (theta_r - theta_0) / 2 pi);
    without, within 1e-4 of pi/2 itself, by a shorter joint path."""
    literal = simulate_reduced(
        load_config(HOPPING, [f"target.theta={THETA_R}", "target.whole_turns=[theta]"])
    )
    cheap = simulate_reduced(load_config(HOPPING, [f"target.theta={THETA_R}"]))
    theta0, theta_r = math.pi / 6, math.pi / 2 + 2 * math.pi
    m = literal.metrics()
    assert m["status"] == "converged"
    assert m["whole_turns"] == ["theta"]
    assert abs(literal.q[-1, 2] - theta_r) <= 1e-4
    assert abs(m["final_error"]["theta"]) <= 1e-4  # not wrapped: the same number
    assert m["turns_from_target"]["theta"] == 0
    assert m["net_winding_turns"]["theta"] == pytest.approx(
        (theta_r - theta0) / (2 * math.pi), abs=1e-4
    )
    # psi (not literal) may end at any equivalent of its target
    assert abs(math.remainder(literal.q[-1, 1], 2 * math.pi)) <= 1e-4

    mc = cheap.metrics()
    assert mc["status"] == "converged" and mc["whole_turns"] == []
    assert abs(cheap.q[-1, 2] - math.pi / 2) <= 1e-4  # the equivalent nearest the start
    assert mc["turns_from_target"]["theta"] == -1
    assert mc["net_winding_turns"]["theta"] == pytest.approx(
        (math.pi / 2 - theta0) / (2 * math.pi), abs=1e-4
    )
    assert _travel(cheap) < _travel(literal)


def test_whole_turns_true_takes_the_joint_targets_literally_too():
    """true: psi ends at its target 0 itself (not at 2 pi k), theta at pi/2 + 2 pi."""
    res = simulate_reduced(
        load_config(HOPPING, [f"target.theta={THETA_R}", "target.whole_turns=true"])
    )
    m = res.metrics()
    assert m["status"] == "converged" and m["whole_turns"] == ["psi", "theta"]
    assert abs(res.q[-1, 1]) <= 1e-4 and abs(res.q[-1, 2] - (math.pi / 2 + 2 * math.pi)) <= 1e-4
    assert m["net_winding_turns"]["psi"] == pytest.approx(-2.0 / (2 * math.pi), abs=1e-4)


def test_a_plan_for_a_literal_target_ends_at_it_on_the_model():
    """The planner's residual is the unwrapped error: the model's body angle ends at theta_r
    itself, and a literal joint at its target itself."""
    cfg = load_config(SPACE, ["target.theta=2*pi", "target.whole_turns=[theta, psi2]"])
    system = make_system(cfg)
    q0 = np.array(cfg.q0())
    plan = plan_path(system, q0, sizes=(0.6, 1.2), max_turns=3)
    assert plan.family != "direct" and abs(plan.residual) <= 1e-9
    assert q0[2] + plan.rotation == pytest.approx(2 * math.pi, abs=1e-9)
    last_psi2 = [v for axis, v in plan.moves if axis == 1][-1]
    assert last_psi2 == pytest.approx(system.qr[1], abs=1e-12)
    # the wrapped psi1 still goes to its nearest equivalent, the literal psi2 to its target
    far = q0 + np.array([4 * math.pi, 4 * math.pi, 0.0])
    eq = nearest_equivalent(system, far)
    assert eq[0] == pytest.approx(system.qr[0] + 4 * math.pi) and eq[1] == system.qr[1]


def test_errors_and_the_start_check_are_literal_for_whole_turns():
    """A start a whole turn from theta_r is at the target without the key and 2 pi away with it
    (so it is not a converged run at t = 0)."""
    sets = ["initial.l=0", "initial.psi=0", "initial.theta=pi/2-2*pi"]
    plain = make_system(load_config(HOPPING, sets))
    literal = make_system(load_config(HOPPING, [*sets, "target.whole_turns=[theta]"]))
    q = np.array([0.0, 2 * math.pi, math.pi / 2 - 2 * math.pi])
    assert plain.errors(q) == pytest.approx([0.0, 0.0, 0.0], abs=1e-12)
    assert literal.errors(q) == pytest.approx([0.0, 0.0, -2 * math.pi], abs=1e-12)
    res = simulate_reduced(load_config(HOPPING, sets))
    assert res.events[0]["kind"] == "at_target"


@pytest.mark.parametrize(
    ("value", "words"),
    [
        ("[l]", "'l' is not an angle"),
        ("[phi]", "did you mean 'psi'"),
        ("3", "expected true, false or a list"),
    ],
)
def test_bad_whole_turns_is_refused_naming_the_field(value, words, capsys):
    with pytest.raises(ConfigError) as exc:
        load_config(HOPPING, [f"target.whole_turns={value}"])
    assert "target.whole_turns" in str(exc.value) and words in str(exc.value)
    assert "target.whole_turns" in exc.value.fields
    assert main(["run", HOPPING, f"--set=target.whole_turns={value}"]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert "target.whole_turns" in err and "Traceback" not in err


def test_whole_turns_resolves_to_names_and_false_to_nothing():
    cfg = load_config(HOPPING, ["target.whole_turns=true"])
    assert cfg.raw["target"]["whole_turns"] == ["psi", "theta"]
    assert validate(cfg.to_dict()) == cfg
    off = load_config(HOPPING, ["target.whole_turns=false"])
    assert "whole_turns" not in off.raw["target"] and off == load_config(HOPPING)
    with pytest.raises(ConfigError, match="no angle coordinates"):
        load_config("chained_form", ["target.whole_turns=true"])
