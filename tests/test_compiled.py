"""The compiled reduced batch (vcc_mj.sim.plants.compiled) gives RK4Plant's numbers: the same
rows -- statuses, reasons, final states, every metric -- on the fixed schedule with the
departure first (the region-of-attraction grid, with its P2 trips and H(q0) = 0 starts) and on
the event schedule; and batches it does not cover fall back to RK4Plant, saying why."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from pins import BATCH_KINDS, Comparison, coordinate_kind

from vcc_mj.config import load_config
from vcc_mj.errors import ConfigError
from vcc_mj.sim.plants import compiled
from vcc_mj.simulation import simulate_batch_reduced

pytestmark = pytest.mark.skipif(not compiled.available(), reason="numba is not installed")

FIELDS = ("q_final", "t_final", "peak_u", "switch_time", "H_switch", "F_switch", "N_switch")
FIELDS += ("N_excursion", "min_margin", "joint_path", "converged_time", "rest_time")


def _starts(cfg, n: int = 60, every: int = 7) -> np.ndarray:
    """A sample of the 60 x 60 grid of specs/space_roa_reduced.yaml: every 7th cell (P2 trips,
    runs to T) and the column psi1 = psi1_r, where H(q0) = 0 and the departure runs first."""
    g = np.linspace(-np.pi + np.pi / n, np.pi - np.pi / n, n)
    a, b = np.meshgrid(g, g, indexing="ij")
    q0 = np.column_stack([a.ravel(), b.ravel()])[::every]
    col = np.column_stack([np.full(n // 4, g[16]), g[::4]])  # g[16] = -0.45 pi = psi1_r
    col = col if every < 100 else col[::4]
    q0 = np.vstack([q0, col])
    return np.column_stack([q0, np.full(len(q0), cfg.q0()[2])])


def _check_equal(overrides: list[str], q0: np.ndarray, name: str = "space_robot") -> Any:
    """In one process the two paths evaluate the same formulas in the same order: measured
    bit-for-bit equal; asserted at the pins' tolerances (libm's atan2 in the kernel may round
    one unit differently from numpy's), statuses and reasons exactly."""
    cfg = load_config(name, overrides)
    fast = simulate_batch_reduced(cfg, q0=q0, dt=2e-3)
    ref = simulate_batch_reduced(cfg, q0=q0, dt=2e-3, compiled=False)
    assert fast.info["plant"] == "CompiledPlant" and ref.info["plant"] == "RK4Plant"
    assert list(fast.status) == list(ref.status)
    assert list(fast.reason) == list(ref.reason)
    assert len(set(fast.reason_names())) >= 2  # the sample has trips and runs to the end
    cmp = Comparison([])
    for j, c in enumerate(cfg.coordinates):
        cmp.add(f"q_final.{c}", coordinate_kind(c), fast.q_final[:, j], ref.q_final[:, j])
    for k, kind in BATCH_KINDS.items():
        if hasattr(fast, k):
            cmp.add(k, kind, getattr(fast, k), getattr(ref, k))
    # every other number at the angles' tolerance (they were equal bit for bit on the machine
    # that wrote this: numpy's and libm's atan2 agreed on every state)
    for k in FIELDS:
        cmp.add(k, coordinate_kind("psi1"), getattr(fast, k), getattr(ref, k))
    assert not cmp.failures(), cmp.failures()
    np.testing.assert_array_equal(fast.saturation_count, ref.saturation_count)
    np.testing.assert_array_equal(fast.cycles, ref.cycles)
    assert fast.info["steps"] == ref.info["steps"]
    return fast


def test_compiled_rows_equal_rk4plant_rows():
    """The grid's schedule (fixed, the departure first) on five starts: the paper's, two more
    that run to the end, one on H(q0) = 0 (the departure's event, then the shifted switch)
    and two that trip the P2 guard, on a shortened run (RK4Plant steps in lockstep as often
    as its slowest run)."""
    cfg = load_config("space_robot")
    th = cfg.q0()[2]
    starts = [[1.0, 0.0], [-0.45 * np.pi, 0.25 * np.pi], [-1.8, 1.0], [1.5, 2.0]]
    q0 = np.array([cfg.q0(), *([a, b, th] for a, b in starts)])
    _check_equal(["schedule.depart=true", "simulation.T=2"], q0)


def test_progress_reports_hand_back_instants_without_changing_a_row():
    """With a progress callback the kernel hands an instant back to the loop every 0.1 s of
    simulated time (a bar that moves); the loop's bookkeeping there is the kernel's, so every
    row is bit for bit the row without reports."""
    cfg = load_config("space_robot", ["schedule.depart=true", "simulation.T=2"])
    th = cfg.q0()[2]
    q0 = np.array([cfg.q0(), [-0.45 * np.pi, 0.25 * np.pi, th], [1.5, 2.0, th]])
    seen: list[float] = []
    with_bar = simulate_batch_reduced(cfg, q0=q0, dt=2e-3, progress=seen.append)
    quiet = simulate_batch_reduced(cfg, q0=q0, dt=2e-3)
    assert with_bar.info["plant"] == quiet.info["plant"] == "CompiledPlant"
    assert len(seen) >= 15 and seen == sorted(seen)  # 2 s at 0.1 s (less the tripped runs')
    for k in ("q_final", *FIELDS):
        np.testing.assert_array_equal(getattr(with_bar, k), getattr(quiet, k), err_msg=k)
    assert list(with_bar.reason) == list(quiet.reason)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("overrides", "every"),
    [
        (["schedule.depart=true"], 300),
        (["schedule.depart=true"], 7),
        (["schedule.kind=event", "schedule.depart=true", "simulation.T=6"], 300),
    ],
    ids=["fixed_few", "fixed_grid_sample", "event"],
)
def test_compiled_rows_equal_rk4plant_rows_on_samples_of_the_grid(overrides, every):
    """Every 300th or every 7th cell of the 60 x 60 grid and the departure starts, the fixed
    schedule at the paper's T = 4 s (one run runs out of its step budget) and the event
    schedule (its stage-1 event)."""
    cfg = load_config("space_robot", overrides)
    _check_equal(overrides, _starts(cfg, every=every))


#: starts of the converged schedule: the paper's, three that converge first on the 30 x 30
#: grid (about 10 s), one on H(q0) = 0 (its first cycle starts with the departure), one that
#: trips the P2 guard and one that needs a second cycle
CYCLES_STARTS = [
    (-0.65 * np.pi, 0.25 * np.pi),
    (-2.40855437, 2.40855437),
    (-0.9424778, -0.52359878),
    (-0.73303829, -1.15191731),
    (-0.45 * np.pi, 0.2),
    (1.0, 0.0),
    (-1.8, 1.0),
]
#: looser tolerances that end each event of the converged schedule within a few seconds
QUICK_CYCLES = ["schedule.H_tol=1e-2", "schedule.F_tol=1e-3", "schedule.N_tol=1e-3"]
QUICK_CYCLES += ["schedule.theta_tol=1e-3", "tolerance.theta=1e-2", "tolerance.joints=1e-2"]


def _cycles_starts(cfg, rows: list[int]) -> np.ndarray:
    th = cfg.q0()[2]
    return np.array([[*CYCLES_STARTS[i], th] for i in rows])


def test_cycles_schedule_rows_equal_rk4plant_rows():
    """The converged schedule (space_robot_converged: departure, stage 1 to its event, stage 2
    to the joints' target -- the event AtTarget -- and another cycle if theta is off, u_limit's
    uniform scaling) on the compiled plant: RK4Plant's rows, on a short run with looser
    tolerances (RK4Plant steps the whole batch to the slowest run's end)."""
    overrides = [*QUICK_CYCLES, "simulation.T=5"]
    cfg = load_config("space_robot_converged", overrides)
    fast = _check_equal(overrides, _cycles_starts(cfg, [0, 4, 5]), "space_robot_converged")
    assert list(fast.status_names()) == ["converged", "converged", "failed"]
    assert fast.converged_time[0] < 5 and fast.cycles[1] == 1


@pytest.mark.slow
def test_cycles_schedule_rows_equal_rk4plant_rows_at_the_configs_tolerances():
    """The converged schedule as configured (T = 20 s): runs converging after 10-18 s, one
    of them in a second cycle, a P2 trip and stage 1 timed out."""
    cfg = load_config("space_robot_converged")
    fast = _check_equal([], _cycles_starts(cfg, list(range(7))), "space_robot_converged")
    assert max(fast.cycles) == 2 and "converged" in fast.status_names()


def test_trip_messages_are_the_supervisors():
    """A P2 trip found by the compiled plant is the supervisor's: the same message."""
    cfg = load_config("space_robot", ["simulation.T=1"])
    q0 = np.array([[1.0, 0.0, cfg.q0()[2]], cfg.q0()])  # right of the singular curve (Fig. 5)
    fast = simulate_batch_reduced(cfg, q0=q0, dt=2e-3)
    ref = simulate_batch_reduced(cfg, q0=q0, dt=2e-3, compiled=False)
    assert fast.reason[0] == ref.reason[0] == "singular_P2"
    assert fast.t_final[0] == ref.t_final[0]


def test_batches_it_does_not_cover_fall_back():
    cfg = load_config("space_robot", ["simulation.T=0.2", "schedule.Ts=0.1"])
    res = simulate_batch_reduced(cfg, params={"r": [0.15, 0.2]})
    assert res.info["plant"] == "RK4Plant" and "vary" in res.info["not_compiled"]
    loops = load_config("space_robot_converged", ["simulation.T=0.2", "schedule.loop_size=0.3"])
    assert "loops" in simulate_batch_reduced(loops).info["not_compiled"]
    hop = load_config("hopping_robot", ["simulation.T=0.2", "schedule.Ts=0.1"])
    assert simulate_batch_reduced(hop).info["plant"] == "RK4Plant"
    with pytest.raises(ConfigError, match="does not cover"):
        simulate_batch_reduced(hop, compiled=True)
    assert simulate_batch_reduced(cfg, compiled=False).info["not_compiled"] == "compiled = False"


def test_global_schedule_rows_equal_rk4plant_rows():
    """Planned joint legs (their event JointsReached, u_limit's slowing of the N row), the
    plans made by the schedule at the instants the kernel hands back, runs leaving at rest:
    no atan2 on this path (no stage 1), so the two paths agree bit for bit."""
    cfg = load_config("space_robot_global", ["simulation.T=5"])
    # the two starts of the 3 x 3 sweep that converge first (2.3 s and 2.8 s)
    q0 = np.array([[2.0, 2.0, cfg.q0()[2]], [0.0, -2.0, cfg.q0()[2]]])
    fast = simulate_batch_reduced(cfg, q0=q0)
    ref = simulate_batch_reduced(cfg, q0=q0, compiled=False)
    assert fast.info["plant"] == "CompiledPlant"
    assert list(fast.status) == list(ref.status) == ["converged"] * 2
    assert np.all(np.isfinite(fast.rest_time))
    for k in (*FIELDS, "cycles", "saturation_count"):
        np.testing.assert_array_equal(getattr(fast, k), getattr(ref, k), err_msg=k)


def test_a_threads_sweep_gives_the_rows_of_an_inprocess_sweep(tmp_path):
    """``--scheduler threads``: the chunks on threads of this process (the kernel releases the
    GIL), the same rows as one chunk after another."""
    from vcc_mj.sweep.runner import run_sweep
    from vcc_mj.sweep.spec import parse_spec

    spec = parse_spec(
        {
            "base": "space_robot",
            "model": "reduced",
            "overrides": ["simulation.T=1", "schedule.Ts=0.3"],
            "grid": {"initial.psi1": {"linspace": [-2.0, -1.0, 3]}, "initial.psi2": [0.2, 0.8]},
            "chunk_size": 2,
        }
    )
    thr = run_sweep(spec, tmp_path / "t", scheduler="threads", workers=2, progress=False)
    one = run_sweep(spec, tmp_path / "i", scheduler="inprocess", progress=False)
    assert thr.summary["scheduler"] == "threads" and len(thr.computed) == 3
    for key in ("status", "reason", "final_theta", "t_final", "peak_psi1_dot", "rest_time"):
        np.testing.assert_array_equal(thr.columns[key], one.columns[key], err_msg=key)


def test_a_sweep_of_one_chunk_starts_no_cluster(tmp_path):
    """A cluster would parallelise nothing: the one chunk runs in this process."""
    from vcc_mj.sweep.runner import run_sweep
    from vcc_mj.sweep.spec import parse_spec

    spec = parse_spec(
        {
            "base": "space_robot",
            "model": "reduced",
            "overrides": ["simulation.T=0.5", "schedule.Ts=0.3"],
            "grid": {"initial.psi2": [0.2, 0.8]},
        }
    )
    res = run_sweep(spec, tmp_path / "o", scheduler="local", progress=False)
    assert res.summary["scheduler"] == "inprocess" and res.summary["counts"]["not_converged"] == 2


def test_auto_runs_compiled_chunks_on_threads_and_the_rest_on_a_cluster():
    """``--scheduler auto`` (the default): threads where the first chunk is a compiled batch,
    a LocalCluster of processes for the numpy batch (parameters varying in a chunk) and for
    MuJoCo -- only where the chunks run changes, never a row."""
    from vcc_mj.sweep.plan import plan_chunks
    from vcc_mj.sweep.runner import choose_scheduler
    from vcc_mj.sweep.spec import parse_spec

    def chosen(model: str, grid: dict) -> str:
        spec = parse_spec({"base": "space_robot", "model": model, "grid": grid})
        return choose_scheduler(spec, plan_chunks(spec.configs(), model, spec.chunk_size))

    assert chosen("reduced", {"initial.psi2": [0.2, 0.8]}) == "threads"
    assert chosen("reduced", {"params.r": [0.15, 0.2]}) == "local"
    assert chosen("mujoco", {"initial.psi2": [0.2, 0.8]}) == "local"
