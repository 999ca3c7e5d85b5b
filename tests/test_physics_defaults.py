"""The physics-defaults study's choice (vcc_mj.studies.physics_defaults): the setting a sweep
spec is told to run must pass where that sweep runs, not only near the paper's start."""

from __future__ import annotations

import math

import numpy as np

from vcc_mj.studies import physics_defaults as pd
from vcc_mj.sweep.spec import load_spec


def _row(scenario: str, timestep: float, passes: bool, kv_factor: float = 1.0) -> dict:
    return {
        "scenario": scenario,
        "integrator": "RK4",
        "timestep": timestep,
        "kv_factor": kv_factor,
        "control_rate": 1000.0,
        "passes": passes,
    }


def test_a_setting_that_fails_on_the_sweeps_grid_is_not_chosen():
    # 0.2 ms passes on both paper scenarios but not on the sample of the space_roa grid (the
    # case measured on the PI + feed-forward servo): the choice is the finer step
    rows = [_row(s, 2e-4, True) for s in pd.FULL] + [_row(pd.ROA_LABEL, 2e-4, False)]
    rows += [_row(s, 5e-5, True) for s in pd.CHOSEN]
    best, passing, _ = pd.choose(rows)
    assert best == ("RK4", 5e-5, 1.0, 1000.0)
    assert set(passing) == {best}


def test_a_setting_not_measured_on_the_sweeps_grid_is_not_chosen():
    rows = [_row(s, 2e-4, True) for s in pd.FULL]
    assert pd.choose(rows)[0] is None


def test_at_equal_work_the_choice_keeps_the_configs_gain():
    rows = [_row(s, 1e-4, True, f) for s in pd.CHOSEN for f in (0.5, 2.0, 1.0)]
    assert pd.choose(rows)[0] == ("RK4", 1e-4, 1.0, 1000.0)
    # fewer force evaluations win over the config's gain
    rows += [_row(s, 2e-4, True, 0.5) for s in pd.CHOSEN]
    assert pd.choose(rows)[0] == ("RK4", 2e-4, 0.5, 1000.0)


def test_the_sample_is_spread_over_the_sweeps_own_grid_with_its_overrides():
    spec = load_spec(pd.ROA_SPEC)
    base, grid, overrides = pd.roa_sample()
    assert base == spec.base
    assert set(grid) == set(spec.keys)
    assert overrides == [o for o in spec.overrides if not o.startswith("mujoco.")]
    assert "schedule.depart=true" in overrides
    for key, values in grid.items():
        axis = sorted({p[key] for p in spec.points})
        assert len(values) == 5
        assert set(values) <= set(axis)
        # both halves of [-pi, pi) and no two picks in neighbouring cells
        assert min(values) < -2.0 and max(values) > 2.0
        assert np.min(np.diff(sorted(values))) > 10 * (2 * math.pi / len(axis))
