"""VCC closed on MuJoCo's velocity servos for the paper scenarios: what the tests check.

(b) along the run, MuJoCo conserves the angular momentum about the centre of mass (relative drift
    <= 1e-5) and the centre of mass stays put (< 1e-6 m);
(c) the final posture: the actuated coordinates reach their targets, and theta's final error is
    the reduced model's to within 1e-3 rad -- MuJoCo confirms the reduced model's prediction;
(d) no MuJoCo warning during the run; failures (warning, Ctrl-C) give a partial result.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
import pytest
from conftest import COMPLETED, PLAIN_SERVO, bundled_run

from vcc_mj import scenario
from vcc_mj.config import load_config
from vcc_mj.core.stages import Segment, Stage
from vcc_mj.result import read_trajectory_csv
from vcc_mj.runner import write_outputs
from vcc_mj.simulation import mujoco_timing, simulate_mujoco, simulate_reduced

ROBOTS = ("hopping_robot", "space_robot")


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict:
    """Paper scenarios on both models; the MuJoCo runs are written through the runner's output
    step (files on disk). The simulations are the ones tests/test_baseline.py pins (shared)."""
    out = {}
    for name in ROBOTS:
        cfg = load_config(name)
        folder = tmp_path_factory.mktemp(name)
        mj = write_outputs(cfg, bundled_run(name, "mujoco"), folder, figures=False)
        out[name] = {
            "cfg": cfg,
            "mujoco": mj.result,
            "metrics": mj.metrics,
            "dir": folder,
            "reduced": bundled_run(name, "reduced"),
        }
    return out


@pytest.mark.parametrize("name", ROBOTS)
def test_run_is_clean(runs, name: str) -> None:
    """(d) no MuJoCo warning, no NaN, no saturation of the servos in the paper scenarios."""
    m = runs[name]["metrics"]
    # the paper's fixed Ts leaves 3.7e-3 (space) and 0.35 rad (hopping): an honest miss
    assert m["status"] == "not_converged" and m["reason"] == "run_ended", m["message"]
    assert m["saturation_count"] == 0
    cfg = runs[name]["cfg"]
    assert m["final_time"] == pytest.approx(cfg.simulation["T"], abs=1e-9)
    assert m["integrator"] == cfg.mujoco["integrator"] and m["kv"] == cfg.mujoco["kv"]
    assert m["timestep"] == cfg.mujoco["timestep"]
    assert m["control_rate"] == cfg.mujoco["control_rate"]
    steps = round(cfg.simulation["T"] / cfg.mujoco["timestep"])
    assert m["physics_steps"] == steps


@pytest.mark.parametrize("name", ROBOTS)
def test_momentum_and_centre_of_mass_are_conserved(runs, name: str) -> None:
    """(b) MuJoCo itself holds L = 0 and the centre of mass still, with the chosen settings."""
    res, m = runs[name]["mujoco"], runs[name]["metrics"]
    assert m["relative_momentum_drift"] <= 1e-5
    assert m["com_drift"] < 1e-6
    # the drift's denominator is the base body's own share, which is far from zero in the run
    assert m["peak_base_angular_momentum"] > 0.1
    # the logged columns agree with the metrics
    assert np.max(np.abs(res.extra["L_z"])) <= m["max_abs_angular_momentum"]
    com = np.column_stack([res.extra["com_x"], res.extra["com_y"]])
    assert np.max(np.hypot(*(com - com[0]).T)) <= m["com_drift"] + 1e-15


@pytest.mark.parametrize("name", ROBOTS)
def test_final_posture_matches_the_reduced_model(runs, name: str) -> None:
    """(c) actuated coordinates at their targets; theta's final error = the reduced model's.

    For the hopping robot the reduced model's theta misses its target by 0.354 rad (Ts = 0.2 s
    is too short, see the brief); MuJoCo must miss it by the same amount, not do better or worse.
    """
    mj, red = runs[name]["mujoco"], runs[name]["reduced"]
    e_mj, e_red = mj.final_error(), red.final_error()
    c1, c2, th = mj.coordinates
    # the paper's lambda1 = 1 (hopping) leaves l at 3.5e-4 m after 8 s on the reduced model too
    assert abs(e_mj[c1]) < 1e-3
    assert abs(e_mj[c1] - e_red[c1]) < 1e-4
    assert abs(e_mj[c2]) < 1e-6
    assert abs(e_mj[th] - e_red[th]) < 1e-3
    # Along the way the two models differ by more (1e-2 rad in theta right after the hopping
    # robot's switch, where the waist input steps by -10.5 rad/s and the servo lags by ~1 ms;
    # 6e-2 rad in the space robot's psi2, the zero dynamics that integrates the lag in stage 1):
    # docs/physics.md. Stage 2's feedback takes that out again, which is what is asserted.


@pytest.mark.parametrize("name", ROBOTS)
def test_run_writes_the_reduced_files_plus_momentum(runs, name: str) -> None:
    """`vcc-mj run CONFIG --model mujoco`: trajectory.csv with L_z and the centre of mass per
    row, metrics.json with the momentum and integrator keys."""
    folder = runs[name]["dir"]
    cols = read_trajectory_csv(folder / "trajectory.csv")
    res = runs[name]["mujoco"]
    for c in (
        "time",
        *res.coordinates,
        *res.inputs,
        "H",
        "F",
        "N",
        "stage",
        "L_z",
        "com_x",
        "com_y",
    ):
        assert c in cols, c
    assert len(cols["time"]) == len(res.t)
    np.testing.assert_allclose(cols["L_z"], res.extra["L_z"], rtol=1e-15)
    doc = json.loads((folder / "metrics.json").read_text())
    for key in (
        "max_abs_angular_momentum",
        "relative_momentum_drift",
        "com_drift",
        "integrator",
        "timestep",
        "kv",
        "control_rate",
        "saturation_count",
    ):
        assert key in doc, key
    assert doc["model"] == "mujoco"
    assert doc["switch_time"] == pytest.approx(runs[name]["cfg"].schedule["Ts"], abs=1e-9)


def test_a_mujoco_warning_fails_the_run_with_a_partial_result() -> None:
    """(d) an unstable setting (explicit RK4, kv = 5000: the servo's pole is beyond RK4's
    stability limit at this step) is reported, not hidden."""
    cfg = load_config("space_robot", ["mujoco.kv=5000", "mujoco.timestep=1e-4", *PLAIN_SERVO])
    res = simulate_mujoco(cfg)
    assert res.status == "failed" and res.reason == "mujoco_warning"
    assert "mjWARN_BADQACC" in res.message
    assert len(res.t) >= 1 and res.t[-1] < 0.1


def test_commanded_speeds_beyond_the_ctrlrange_are_counted() -> None:
    """The paper's space-robot start needs psi2_dot = 65.7 rad/s: with u_max = 20 it saturates."""
    cfg = load_config("space_robot", ["mujoco.u_max=20", "simulation.T=0.05", "schedule.Ts=0.05"])
    res = simulate_mujoco(cfg)
    assert res.status in COMPLETED
    assert res.info["saturation_count"] > 0
    assert res.info["saturation_count_per_input"]["psi2_dot"] > 0
    assert np.max(np.abs(res.extra["ctrl_psi2_dot"])) <= 20.0


def test_interrupt_returns_the_partial_result(monkeypatch) -> None:
    cfg = load_config("space_robot", ["simulation.T=0.5"])
    calls = {"n": 0}
    real_step = mujoco.mj_step
    # a single run steps one physics step per call (its joints' work is metered on each)
    substeps = mujoco_timing(cfg).substeps

    def step(model, data, nstep=1):
        calls["n"] += nstep
        if calls["n"] > 50 * substeps:  # 50 control periods: t = 0.05 s
            raise KeyboardInterrupt
        real_step(model, data, nstep=nstep)

    monkeypatch.setattr(mujoco, "mj_step", step)
    res = simulate_mujoco(cfg)
    assert res.status == "interrupted" and res.reason == "interrupted"
    assert 0.04 < res.t[-1] < 0.06


@dataclass(frozen=True)
class _HHalved:
    """Event |H| - h0/2."""

    system: Any
    h0: float

    def __call__(self, q: np.ndarray) -> np.ndarray | float:
        v = np.abs(self.system.H(q)) - self.h0 / 2
        return float(v) if np.ndim(v) == 0 else v

    def key(self) -> tuple:
        return ("H halved", self.h0)


class _EventSchedule:
    """Stage 1 until |H| has halved (an event), with its own lambda2; then stage 2."""

    def __init__(self, ctl, T: float) -> None:
        self.ctl, self.T = ctl, T

    def start(self, t0: float, q0: np.ndarray) -> Segment:
        h0 = abs(float(self.ctl.system.H(q0)))
        return Segment(Stage.STAGE1, self.T, event=_HHalved(self.ctl.system, h0), lambda2=5.0)

    def advance(self, t: float, q: np.ndarray, seg: Segment) -> Segment | None:
        return Segment(Stage.STAGE2, self.T) if seg.stage == Stage.STAGE1 else None


def test_schedule_objects_drive_the_mujoco_loop(monkeypatch) -> None:
    """A new schedule (event-ended segment, stage-specific lambda2) works in MuJoCo unchanged and
    switches where the reduced model does, to within a control period and the servo lag."""
    monkeypatch.setattr(scenario, "make_schedule", lambda spec, T, ctl: _EventSchedule(ctl, T))
    cfg = load_config("space_robot", ["simulation.T=1.0"])
    red, mj = simulate_reduced(cfg), simulate_mujoco(cfg)
    assert mj.status in COMPLETED and red.status in COMPLETED
    # |H| halves at t = ln 2 / lambda1 with H_dot = -lambda1 H
    assert red.switch_times[0] == pytest.approx(np.log(2) / cfg.gains["lambda1"], abs=1e-6)
    # MuJoCo ends the segment at the first control instant where its own |H| is below half: the
    # switch row (logged with the old stage) has |H| <= h0/2, one control period of H_dot above
    h0 = abs(float(red.H[0]))
    k = int(np.flatnonzero(mj.t == mj.switch_times[0])[0])
    assert mj.stage[k] == Stage.STAGE1 and mj.stage[k + 1] == Stage.STAGE2
    step = cfg.gains["lambda1"] * h0 / 2 / cfg.mujoco["control_rate"]
    assert h0 / 2 - 1.5 * step < abs(mj.H[k]) <= h0 / 2
    # within a control period of the reduced model's: the servo (PI + computed-torque
    # feed-forward) tracks u; a plain velocity servo switches up to 10 ms late, its psi1 pushed
    # back by the reaction of psi2 braking from 65.7 rad/s (docs/physics.md)
    assert abs(mj.switch_times[0] - red.switch_times[0]) < 1 / cfg.mujoco["control_rate"]
    # the segment's own lambda2 is the one used
    from vcc_mj.scenario import build

    ctl, _ = build(cfg)
    u_seg, _ = ctl.input(mj.q[0], Stage.STAGE1, lambda2=5.0)
    u_cfg, _ = ctl.input(mj.q[0], Stage.STAGE1)
    np.testing.assert_allclose(mj.u[0], u_seg, rtol=1e-14)
    assert not np.allclose(mj.u[0], u_cfg, rtol=1e-3)
