"""Shared fixtures: configs of the paper scenarios and their reduced systems."""

from __future__ import annotations

import numpy as np
import pytest

from vcc_mj.config import load_config
from vcc_mj.systems import make_system
from vcc_mj.vcc import Gains, VCCController

PAPER_SCENARIOS = ("chained_form", "hopping_robot", "space_robot")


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
