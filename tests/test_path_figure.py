"""The run's joint path on the singular-curve map (vcc_mj.path_figure): path.png of a run and
the predicted path of ``vcc-mj check --plot``, with the schedule's switches or planned legs at
the places the run was when they happened."""

from __future__ import annotations

import numpy as np
import pytest

from vcc_mj import path_figure
from vcc_mj.cli import main
from vcc_mj.config import load_config
from vcc_mj.path_figure import applies, plan_legs, switch_points
from vcc_mj.simulation import simulate_reduced

PNG = b"\x89PNG\r\n\x1a\n"
#: the global schedule across the P2 curves (a start the robust schedule cannot turn)
ACROSS = ["initial.psi1=1.1", "initial.psi2=-2.3", "target.theta=2.5"]
SETS = [arg for a in ACROSS for arg in ("--set", a)]


@pytest.fixture(scope="module")
def global_run():
    return simulate_reduced(load_config("space_robot_global", ACROSS))


def test_the_global_schedule_legs_are_where_the_joints_went(global_run):
    res = global_run
    assert res.status == "converged"
    plans = plan_legs(res)
    assert len(plans) == len(res.info["plans"]) >= 1
    first = plans[0]
    np.testing.assert_allclose(first["points"][0], [1.1, -2.3])  # the start
    assert len(first["points"]) - 1 == len(res.info["plans"][0]["plan"]["moves"])
    for a, b in zip(first["points"], first["points"][1:], strict=False):
        assert sum(x != y for x, y in zip(a, b, strict=True)) <= 1  # one joint per leg
    # every leg's end is on the path: the joints passed within the legs' tolerance of it
    # (schedule.move_tol, 1e-3 in the config; the last leg's end is where the joints stop)
    q = res.q[:, :2]
    for point in first["points"][1:]:
        assert np.min(np.max(np.abs(q - np.asarray(point)), axis=1)) <= 2e-3
    np.testing.assert_allclose(res.q[-1, :2], plans[-1]["points"][-1], atol=2e-3)
    assert first["family"] in ("turns", "loops", "direct")
    assert first["t0"] == 0.0 and 0 < first["t1"] <= res.t[-1]


def test_switches_are_marked_where_the_run_switched():
    res = simulate_reduced(load_config("space_robot_robust"))
    pts = switch_points(res)
    assert len(pts) == len(res.switch_times) >= 2
    for t, x, y in pts:
        k = np.searchsorted(res.t, t, side="right") - 1
        assert res.t[k] <= t and (x, y) == (res.q[k, 0], res.q[k, 1])


def test_a_run_writes_its_path_on_the_map(tmp_path):
    out = tmp_path / "run"
    assert main(["run", "space_robot_global", *SETS, "--out", str(out)]) == 0
    assert (out / "path.png").read_bytes()[:8] == PNG
    assert (out / "path.png").stat().st_size > 20_000  # a drawn map, not an empty canvas


def test_robots_without_a_map_say_why_and_write_no_path(tmp_path):
    assert "no singular curves" in applies(load_config("chained_form"))
    assert "two actuated joints; this robot has 3" in applies(
        load_config("three_joint_space_robot")
    )
    out = tmp_path / "chained"
    assert main(["run", "chained_form", "--out", str(out)]) in (0, 3)
    assert (out / "response.png").exists()
    assert not (out / "path.png").exists()


def test_check_plot_draws_the_predicted_path(tmp_path, capsys, monkeypatch):
    """The diagnosis keeps its predicted run (Diagnosis.predicted_run), which the map draws."""
    drawn = []
    original = path_figure.joint_path_figure

    def spy(cfg, results, path, **kw):
        drawn.extend(results)
        return original(cfg, results, path, **kw)

    monkeypatch.setattr(path_figure, "joint_path_figure", spy)
    png = tmp_path / "map.png"
    args = ["check", "space_robot_global", *SETS]
    assert main([*args, "--plot", str(png)]) == 0
    assert png.read_bytes()[:8] == PNG
    assert [r.model for r in drawn] == ["reduced"] and drawn[0].status == "converged"
    assert drawn[0].info["plans"]  # its legs are marked
    assert f"singular curves: {png}" in capsys.readouterr().out
