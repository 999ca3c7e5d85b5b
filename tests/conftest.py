"""Shared fixtures: configs of the paper scenarios, their reduced systems, cached runs."""

from __future__ import annotations

import functools
import os

if os.environ.get("VCC_MJ_ROUNDING_NOISE"):  # before anything computes (tests/rounding_noise.py)
    import rounding_noise

    rounding_noise.install(int(os.environ["VCC_MJ_ROUNDING_NOISE"]))
    # numba cannot compile the noisy wrappers: the batches run on the numpy plant, whose rows
    # the compiled one equals (docs/testing.md); the spatial holonomy runs on numpy
    from vcc_mj.multibody import spatial_compiled
    from vcc_mj.sim.plants import compiled

    compiled.numba = None
    spatial_compiled.numba = None

import numpy as np
import pytest

from vcc_mj.config import load_config
from vcc_mj.core.control import Gains, VCCController
from vcc_mj.result import SimulationResult
from vcc_mj.runner import simulate
from vcc_mj.scenario import make_system

PAPER_SCENARIOS = ("chained_form", "hopping_robot", "space_robot")
#: statuses of a run that reached its end (whether or not within tolerance)
COMPLETED = ("converged", "not_converged")


@pytest.fixture(params=PAPER_SCENARIOS)
def scenario(request):
    return request.param


@pytest.fixture
def cfg(scenario):
    return load_config(scenario)


@pytest.fixture
def controller(cfg) -> VCCController:
    return VCCController(make_system(cfg), Gains.from_dict(cfg.gains))


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261213)


#: overrides that give a config the plain velocity servo (no integral part, no feed-forward):
#: what the bundled paper and converged configs had before their servo became PI + feed-forward,
#: and what tests of the plain servo's own properties (model structure, bit-identity) run on
PLAIN_SERVO = ("mujoco.ki=0", "mujoco.feedforward=none")


@functools.cache
def bundled_run(name: str, model: str) -> SimulationResult:
    """One simulation of a bundled scenario, shared by every test that reads it (a MuJoCo run
    of a converged config costs 15-20 s; the tests only read its result)."""
    return simulate(load_config(name), model)


class StandInViewer:
    """mujoco.viewer's passive handle as view_spatial uses it, without a window."""

    def __init__(self, model, data, closes_after=None):
        import contextlib

        import mujoco

        self.data, self.syncs, self.closes_after = data, 0, closes_after
        self.user_scn = mujoco.MjvScene(model, maxgeom=10)
        self.cam = mujoco.MjvCamera()
        self.lock = contextlib.nullcontext

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return None

    def is_running(self):
        return self.closes_after is None or self.syncs < self.closes_after

    def sync(self):
        self.syncs += 1


@pytest.fixture
def stand_in_viewer(monkeypatch):
    """A display for ``vcc-mj view`` without one: ``mujoco.viewer.launch_passive`` returns a
    :class:`StandInViewer`; call the fixture with how many frames until the window "closes"
    (None: never); it returns the list of viewers opened."""
    import mujoco.viewer

    from vcc_mj import viewer

    def make(closes_after=None):
        made = []

        def launch(model, data):
            made.append(StandInViewer(model, data, closes_after))
            return made[-1]

        monkeypatch.setattr(viewer, "display_problem", lambda: None)
        monkeypatch.setattr(mujoco.viewer, "launch_passive", launch)
        return made

    return make
