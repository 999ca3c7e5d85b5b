"""Spatial robots from a config: the attitude fields, the run path, the servo check.

The two-arm satellite's config (configs/two_arm_satellite.yaml) gives its start and target
attitudes as a quaternion, a rotation vector or an axis-angle; ``vcc-mj run`` plans, executes
and re-plans (sim/spatial.py) and writes the usual outputs; ``vcc-mj check`` computes the
servos' stiffness kv h / I_eff over the postures the run visits and refuses it above RK4's
stability limit. The MuJoCo manoeuvre to convergence is a slow test (about 30 s of
simulation).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import vcc_mj
from vcc_mj.cli import EXIT_OK, EXIT_USAGE, main
from vcc_mj.config import load_config, read_raw_config, validate
from vcc_mj.core.spatial.rotations import geodesic, qexp
from vcc_mj.errors import ConfigError
from vcc_mj.multibody.spatial import load_spatial
from vcc_mj.sim.spatial import (
    STABILITY_LIMIT,
    ReducedPlant,
    SpatialScenario,
    servo_check,
    simulate_spatial,
)

NAME = "two_arm_satellite"


def _attitude(value) -> np.ndarray:
    return np.asarray(load_config(NAME, [f"target.attitude={value}"]).raw["target"]["attitude"])


# ---- the attitude fields ---------------------------------------------------------------------
def test_three_forms_of_one_half_turn_resolve_to_one_unit_quaternion():
    forms = [
        "[0, 0, 0, 1]",
        "[0, 0, pi]",
        "{axis: [0, 0, 1], angle: pi}",
        "{axis: [0, 0, 2.5], angle: pi}",  # any non-zero axis, normalised
    ]
    qs = [_attitude(f) for f in forms]
    for q in qs:
        # the same rotation to rounding (a half turn: q and -q are one rotation, both allowed)
        assert float(geodesic(q, [0.0, 0.0, 0.0, 1.0])) <= 1e-15
        assert np.linalg.norm(q) == 1.0


def test_a_quaternion_within_1e_6_of_unit_norm_is_normalised_to_a_fixed_point():
    q = _attitude("[0.5000002, 0.5, 0.5, 0.5]")
    assert np.linalg.norm(q) == 1.0
    again = validate(load_config(NAME, ["target.attitude=[0.5000002, 0.5, 0.5, 0.5]"]).to_dict())
    assert again.raw["target"]["attitude"] == list(q)  # resolved: validates to itself


@pytest.mark.parametrize(
    "value, field, words",
    [
        ("[1, 0, 0, 0.01]", "target.attitude", "unit norm"),
        ("[1, 0, 0, 0, 0]", "target.attitude", "5 values"),
        ("[.nan, 0, 0]", "target.attitude", "finite"),
        ("[1, 0, .inf]", "target.attitude", "finite"),
        ("{axis: [0, 0, 0], angle: 1}", "target.attitude.axis", "must not be zero"),
        ("{axis: [0, 0, 1]}", "target.attitude.angle", "required"),
        ("{axis: [0, 1], angle: 1}", "target.attitude.axis", "3 numbers"),
        ("{axis: [0, 0, 1], angel: 1}", "target.attitude.angel", "did you mean 'angle'"),
        ("yes", "target.attitude", "allowed"),
    ],
)
def test_a_bad_attitude_is_a_config_error_naming_the_field(value, field, words):
    with pytest.raises(ConfigError) as e:
        load_config(NAME, [f"target.attitude={value}"])
    # the field, or its element (target.attitude[2])
    assert any(f.startswith(field) for f in e.value.fields), e.value.fields
    assert words in str(e.value)
    assert field in str(e.value)


def test_target_joints_keep_the_planners_margin_from_their_limits():
    with pytest.raises(ConfigError, match=r"target.pitch1 = 1.49 is out of range.*1.45"):
        load_config(NAME, ["target.pitch1=1.49"])
    load_config(NAME, ["initial.pitch1=1.49"])  # a start may be anywhere in the range


def test_a_planar_key_in_a_spatial_config_is_refused_by_name():
    raw = read_raw_config(NAME)[0]
    raw["gains"] = {"lambda1": 1.0}
    with pytest.raises(ConfigError, match=r"gains: unknown top-level key for a spatial robot"):
        validate(raw)


def test_the_cli_refuses_a_bad_attitude_with_exit_2_and_no_traceback(capsys):
    assert main(["check", NAME, "--set", "initial.attitude=[1, 1, 0, 0]", "--no-predict"]) == (
        EXIT_USAGE
    )
    err = capsys.readouterr().err
    assert err.startswith("vcc-mj: error: ") and "initial.attitude = [1.0, 1.0, 0.0, 0.0]" in err
    assert "unit norm" in err and "Traceback" not in err


def test_the_python_api_refuses_a_zero_axis_naming_the_field():
    with pytest.raises(vcc_mj.ConfigError) as e:
        vcc_mj.load(NAME, {"target.attitude": {"axis": [0, 0, 0], "angle": 1.0}})
    assert e.value.fields == ("target.attitude.axis",) or "target.attitude.axis" in e.value.fields


# ---- the run path ------------------------------------------------------------------------------
def test_a_run_on_the_reduced_model_writes_metrics_and_trajectory(tmp_path, capsys):
    out = tmp_path / "run"
    argv = ["run", NAME, "--model", "reduced", "--out", str(out)]
    argv += ["--set", "target.attitude={axis: [1, 1, 0], angle: 0.6}"]
    argv += ["--set", "target.yaw1=0.1", "--set", "planner.library=32"]
    assert main(argv) == EXIT_OK
    assert "converged, geodesic error" in capsys.readouterr().out
    m = json.loads((out / "metrics.json").read_text())
    assert m["status"] == "converged" and m["reason"] is None
    q, qt = np.array(m["final_quaternion"]), np.array(m["target_quaternion"])
    # the reported error is the final quaternion's geodesic distance, within the tolerance
    assert m["geodesic_error"] == pytest.approx(float(geodesic(q, qt)), abs=1e-15)
    assert m["geodesic_error"] <= m["tolerance"]["attitude"]
    assert m["joint_error"] <= m["tolerance"]["joints"]
    # its axis-angle is the same rotation (to rounding)
    aa = m["final_axis_angle"]
    assert float(geodesic(qexp(np.array(aa["axis"]) * aa["angle"]), q)) <= 1e-12
    assert m["relative_momentum_drift"] is None  # the reduced model has no momentum to drift
    header = (out / "trajectory.csv").read_text().splitlines()[0]
    assert header.startswith("time [s],q_w,q_x,q_y,q_z,yaw1 [rad]")
    assert "geodesic_error [rad]" in header
    assert m["config"]["target"]["attitude"] == list(qt)
    assert (out / "response.png").stat().st_size > 0 and "figure_error" not in m


def test_a_run_is_converged_only_within_the_tolerance():
    # one plan on the reduced model ends about 1e-8 rad off: not within 1e-12
    cfg = load_config(
        NAME,
        [
            "target.attitude=[0.3, 0, 0]",
            "tolerance.attitude=1e-12",
            "planner.max_plans=1",
            "planner.settle=0",
            "planner.library=32",
        ],
    )
    res = simulate_spatial(cfg, "reduced")
    m = res.metrics()
    assert m["status"] == "not_converged" and m["reason"] == "cycles_exhausted"
    assert 1e-12 < m["geodesic_error"] < 1e-6
    assert "planner.max_plans = 1" in m["message"]


def test_the_reduced_plant_turns_the_body_as_the_planners_own_integration():
    """Two integrations of one executed plan: the reduced plant's (Magnus between the control
    instants of the rest-to-rest timeline) and the planner's check (CHECK_STEPS per segment).
    Both are fourth order on the same path, so they agree to their truncation error (~1e-9)."""
    cfg = load_config(NAME, ["target.attitude=[0, 0.4, 0]", "planner.library=32"])
    sc = SpatialScenario.of(cfg)
    _, _, smap = load_spatial(sc.scene, sc.base, sc.actuated)
    planner = sc.planner_of(smap)
    plan = planner.plan(sc.q0, sc.phi0, sc.q_target, sc.phi_target)
    plant = ReducedPlant(sc, smap, None)
    q, phi = plant(sc.q0, plan)
    assert float(geodesic(q, planner.measure(sc.q0, plan))) < 1e-8
    np.testing.assert_allclose(phi, plan.segments[-1].end, rtol=0, atol=1e-14)  # interpolation
    # the executed path took the plan's time at the speed and acceleration bounds
    assert plant.t == pytest.approx(plan.duration(1.8, 20.0) + 0.3, abs=5e-3)


def test_a_mujoco_run_out_of_time_stops_not_converged_with_its_trajectory():
    cfg = load_config(
        NAME, ["simulation.T=0.2", "target.attitude=[0.3, 0, 0]", "planner.library=32"]
    )
    res = simulate_spatial(cfg, "mujoco")
    m = res.metrics()
    assert m["status"] == "not_converged" and m["reason"] == "run_ended"
    assert "simulation.T = 0.2 s" in m["message"]
    assert res.t[0] == 0.0 and res.t[-1] == pytest.approx(0.2, abs=1e-9)
    # MuJoCo keeps the free-floating robot's zero momentum to rounding
    assert m["relative_momentum_drift"] < 1e-8


# ---- the servos' stiffness against the step ----------------------------------------------------
#: the softest posture of the two-arm satellite's joint box (both arms pitched onto their yaw
#: axes), where docs/spatial.md measured MuJoCo RK4 at 5e-5 s blow up from kv 850
SOFT = ["initial.yaw1=0", "initial.pitch1=-1.5", "initial.yaw2=0", "initial.pitch2=1.5"]


def test_check_refuses_a_kv_measured_unstable_naming_the_joint_and_posture(capsys):
    argv = ["check", NAME, "--no-predict", "--set", "mujoco.kv=850"]
    for s in SOFT:
        argv += ["--set", s]
    assert main(argv) == EXIT_USAGE
    err = capsys.readouterr().err
    assert "kv h / I_eff = 2.98 exceeds RK4's stability limit 2.785" in err
    assert "(0.000, -1.500, 0.000, 1.500) rad" in err and "mostly yaw1" in err
    assert "Traceback" not in err


def test_the_files_kv_passes_and_a_stiff_one_warns():
    sc = SpatialScenario.of(load_config(NAME, SOFT))
    model, srobot, smap = load_spatial(sc.scene, sc.base, sc.actuated)
    plan = sc.planner_of(smap).plan(sc.q0, sc.phi0, sc.q_target, sc.phi_target)
    # kv 200 (the file's): 0.70 at the softest posture, a quarter of RK4's limit
    ok = servo_check(model, srobot, plan, 200.0, 5e-5, "RK4", sc.phi0)
    assert ok.ratio == pytest.approx(0.70, abs=0.005) and ok.warnings == ()
    assert ok.refusal() is None
    stiff = servo_check(model, srobot, plan, 600.0, 5e-5, "RK4", sc.phi0)
    assert stiff.ratio == pytest.approx(3 * ok.ratio, rel=1e-12)  # kv h / I_eff is linear in kv
    assert stiff.refusal() is None and len(stiff.warnings) == 1
    assert f"above 0.5 x RK4's stability limit {STABILITY_LIMIT['RK4']:g}" in stiff.warnings[0]
    assert "(0.000, -1.500, 0.000, 1.500) rad" in stiff.warnings[0]
    # an implicit integrator takes the servos' damping implicitly: no limit
    assert servo_check(model, srobot, plan, 850.0, 5e-5, "implicitfast", sc.phi0).refusal() is None
    # the config's own servos: kv, timestep and integrator read from its mujoco section
    stiff_sc = SpatialScenario.of(load_config(NAME, [*SOFT, "mujoco.kv=600"]))
    assert stiff_sc.servo_check(model, srobot, plan) == stiff


# ---- slow: MuJoCo to convergence -----------------------------------------------------------------
@pytest.mark.slow
def test_the_bundled_half_turn_converges_in_mujoco(tmp_path):
    """configs/two_arm_satellite.yaml on MuJoCo (measured: 6.2e-05 rad after 2 plans, 39.1 s
    of manoeuvre, drift 7e-11)."""
    out = vcc_mj.run(load_config(NAME), "mujoco", tmp_path / "run")
    m = out.metrics
    assert m["status"] == "converged"
    assert m["geodesic_error"] <= 1e-4 and m["joint_error"] <= 1e-4
    assert m["relative_momentum_drift"] <= 1e-6
    assert m["manoeuvre_time"] <= 60.0 and m["max_joint_speed"] <= 2.0


def test_export_mjcf_of_a_spatial_robot_is_a_clear_refusal(capsys):
    assert main(["export-mjcf", NAME]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert "its MJCF file as shipped" in err and "Traceback" not in err


def test_view_of_a_spatial_robot_without_a_display_says_so(monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["view", NAME]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert "no display" in err and "--video" in err and "Traceback" not in err


def test_a_watch_sees_every_control_instant_and_changes_nothing():
    """The live viewer's hook (simulate_spatial's ``watch``): handed the MuJoCo plant once,
    then called at every control instant with its time; the run is the same bit for bit."""
    from vcc_mj.sim.spatial import simulate_spatial

    cfg = load_config(NAME, ["target.attitude={axis: [0, 0, 1], angle: 0.3}"])
    seen: dict = {"plants": [], "t": []}

    def watch(plant):
        seen["plants"].append(plant)
        return seen["t"].append

    watched = simulate_spatial(cfg, "mujoco", watch=watch).metrics()
    plain = simulate_spatial(cfg, "mujoco").metrics()
    assert len(seen["plants"]) == 1 and seen["plants"][0].data is not None
    t = np.array(seen["t"])
    dt = 1.0 / cfg.raw["mujoco"]["control_rate"]
    np.testing.assert_allclose(np.diff(t), dt, rtol=1e-9)  # every instant, in order
    assert t[-1] == pytest.approx(watched["manoeuvre_time"], abs=dt)
    assert watched["geodesic_error"] == plain["geodesic_error"]
    assert watched["status"] == plain["status"] == "converged"


def test_a_spatial_runs_video_shows_the_body_and_its_target_ghost(tmp_path):
    """The frames replay the recorded attitude and joints; the ghost at the target attitude is
    drawn over them (frames with and without it differ), and the base is placed so that the
    centre of mass stays at the origin (zero linear momentum from rest)."""
    pytest.importorskip("imageio")
    from vcc_mj import spatial_video
    from vcc_mj.render import RenderUnavailable
    from vcc_mj.sim.spatial import simulate_spatial
    from vcc_mj.video import VideoSettings

    cfg = load_config(NAME, ["simulation.output_dt=0.5"])
    res = simulate_spatial(cfg, "reduced")
    settings = VideoSettings(fps=2, width=96, height=64, speed=10.0)
    try:
        frames = list(spatial_video.spatial_frames(cfg, res, settings))
    except RenderUnavailable as exc:
        pytest.skip(f"no OpenGL backend: {exc}")
    times = settings.frame_times(float(res.t[0]), float(res.t[-1]))
    assert len(frames) == len(times) and frames[0].shape == (64, 96, 3)
    assert not np.array_equal(frames[0], frames[-1])  # the body turned
    rgba = spatial_video.GHOST_RGBA
    try:
        spatial_video.GHOST_RGBA = (0.0, 0.0, 0.0, 0.0)  # an invisible ghost
        bare = next(iter(spatial_video.spatial_frames(cfg, res, settings)))
    finally:
        spatial_video.GHOST_RGBA = rgba
    assert not np.array_equal(bare, frames[0])


@pytest.mark.parametrize("closes_after", [None, 3])
def test_the_live_view_of_a_spatial_run_paces_shows_the_ghost_and_stops_when_closed(
    stand_in_viewer, closes_after
):
    from vcc_mj import viewer

    made = stand_in_viewer(closes_after)
    cfg = load_config(NAME, ["target.attitude={axis: [0, 0, 1], angle: 0.3}"])
    status, message = viewer.view_spatial(cfg, speed=1e3, keep_open=False)
    (v,) = made
    assert v.user_scn.ngeom == 2  # the target's box and the edge of its +z face
    assert v.cam.distance > 0
    if closes_after is None:
        # at 1000x real time about one frame per 1/60 s of wall: a handful, not every instant
        assert status == "converged" and 1 <= v.syncs < 2000
    else:
        assert status == "interrupted" and v.syncs == closes_after
        assert "closing the viewer's window" in (message or "")
