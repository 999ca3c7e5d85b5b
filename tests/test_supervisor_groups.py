"""The supervisor's groups of active runs by control key (one input evaluation per group):
kept as each run's key code, set when the run enters a segment, and grouped in numpy. Checked
at every instant of batches whose runs switch segments and trip against the grouping by a
key call per run (the definition)."""

from __future__ import annotations

import numpy as np

from vcc_mj.config import load_config
from vcc_mj.sim.supervisor import Supervisor
from vcc_mj.simulation import simulate_batch_mujoco, simulate_batch_reduced


def _by_definition(sup: Supervisor) -> dict:
    keys: dict = {}
    for i in np.flatnonzero(sup.active):
        keys.setdefault(sup.segments[i].control_key(), []).append(i)
    return {k: np.array(v) for k, v in keys.items()}


def _checked(monkeypatch) -> list[int]:
    seen = [0]
    groups = Supervisor.groups

    def checked(self: Supervisor) -> dict:
        got, want = groups(self), _by_definition(self)
        assert list(got) == list(want)  # the same keys in the same order
        for k in want:
            assert got[k].dtype == want[k].dtype
            np.testing.assert_array_equal(got[k], want[k])
        seen[0] += 1
        return got

    monkeypatch.setattr(Supervisor, "groups", checked)
    return seen


def _starts(cfg, n: int) -> np.ndarray:
    # a spread of arm angles at the config's theta: some runs trip at the P2 guard, some
    # depart, every one switches
    g = np.linspace(-3.0, 3.0, n)
    return np.stack([g, g[::-1], np.full(n, cfg.q0()[2])], axis=1)


def test_groups_equal_the_definition_at_every_instant_mujoco(monkeypatch):
    seen = _checked(monkeypatch)
    cfg = load_config(
        "space_robot", ["simulation.T=0.25", "schedule.Ts=0.1", "schedule.depart=true"]
    )
    res = simulate_batch_mujoco(cfg, q0=_starts(cfg, 10), nthread=1)
    assert seen[0] > 100
    assert len(set(res.status_names())) > 1 or len(set(res.reason_names())) > 1


def test_groups_equal_the_definition_at_every_instant_reduced(monkeypatch):
    seen = _checked(monkeypatch)
    cfg = load_config(
        "space_robot", ["simulation.T=0.3", "schedule.Ts=0.1", "schedule.depart=true"]
    )
    simulate_batch_reduced(cfg, q0=_starts(cfg, 8), compiled=False)  # numpy: the loop steps
    assert seen[0] > 100
