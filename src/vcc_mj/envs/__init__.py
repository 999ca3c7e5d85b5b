"""Gymnasium environments over the MuJoCo plants, and VCC as their reference policy.

Needs the optional extra ``rl`` (``pip install 'vcc-mj[rl]'``, which brings gymnasium). Importing
this package registers:

==================================  =================================  ========================
id                                  config (``VCCEnv(config=...)``)    draws at reset
==================================  =================================  ========================
``vcc_mj/SpaceRobotReorient-v0``    ``space_robot_robust``              :data:`SPACE_DRAWS`
``vcc_mj/HoppingRobotFlight-v0``    ``hopping_robot_robust``            :data:`HOPPING_DRAWS`
``vcc_mj/HoppingRobotGait-v0``      ``hopping_robot_gait``              the rough ground's steps
``vcc_mj/SatelliteReorient3D-v0``   ``two_arm_satellite``               Haar attitudes
==================================  =================================  ========================

The first two are :class:`VCCEnv`: they step at 100 Hz (``control_rate``) and truncate at the
config's ``simulation.T`` (25 s and 40 s: the robust configs' run length, ``time_limit``);
every keyword of :class:`VCCEnv` can be given to ``gymnasium.make``. The gait's
(:class:`~vcc_mj.envs.gait.HoppingGaitEnv`) hops on a ground, the gait controller
(:class:`~vcc_mj.envs.gait.GaitPolicy`) its reference policy. The spatial one
(:class:`~vcc_mj.envs.satellite.SatelliteEnv`) turns the two-arm satellite on SO(3):
quaternion and joints observed, joint speeds commanded, the spatial planner
(:class:`~vcc_mj.envs.satellite.SatellitePolicy`) its reference policy. docs/envs.md has the
observation, action, reward and the success rate of :class:`VCCPolicy` (measured by
``vcc-mj study envs_success``).
"""

from __future__ import annotations

from typing import Any

try:
    import gymnasium
except ImportError as exc:  # pragma: no cover - depends on the installed extras
    raise ImportError(
        "vcc_mj.envs needs gymnasium: pip install 'vcc-mj[rl]' (or pip install gymnasium)"
    ) from exc

from .env import VCCEnv
from .gait import GAIT_OVERRIDES, GaitPolicy, HoppingGaitEnv
from .policy import VCCPolicy
from .satellite import SatelliteEnv, SatellitePolicy

#: Start and target draws of the space robot: uniform within these half widths [rad] of
#: (psi1, psi2, theta) around the paper's start and target.
SPACE_DRAWS: dict[str, Any] = {
    "start_spread": (0.3, 0.3, 0.3),
    "target_spread": (0.2, 0.2, 0.5),
}
#: The same for the hopping robot's (l [m], psi [rad], theta [rad]).
HOPPING_DRAWS: dict[str, Any] = {
    "start_spread": (0.2, 0.3, 0.3),
    "target_spread": (0.1, 0.2, 0.5),
}

ENVS: dict[str, dict[str, Any]] = {
    "vcc_mj/SpaceRobotReorient-v0": {
        "config": "space_robot_robust",
        **SPACE_DRAWS,
    },
    "vcc_mj/HoppingRobotFlight-v0": {
        "config": "hopping_robot_robust",
        **HOPPING_DRAWS,
    },
}


#: The environments with their own class: the hopper with a foot hopping on a ground
#: (:mod:`vcc_mj.envs.gait`, docs/hopping.md; the gait controller :class:`GaitPolicy` its
#: reference policy) and the spatial satellite (:class:`SatelliteEnv`): id -> (entry point,
#: keyword arguments).
OWN_ENVS: dict[str, tuple[str, dict[str, Any]]] = {
    "vcc_mj/HoppingRobotGait-v0": (
        "vcc_mj.envs.gait:HoppingGaitEnv",
        {"config": "hopping_robot_gait", "overrides": GAIT_OVERRIDES},
    ),
    "vcc_mj/SatelliteReorient3D-v0": (
        "vcc_mj.envs.satellite:SatelliteEnv",
        {"config": "two_arm_satellite"},
    ),
}


def register() -> None:
    """Register the environments with Gymnasium (done on import; a second call is a no-op)."""
    for env_id, kwargs in ENVS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point="vcc_mj.envs.env:VCCEnv", kwargs=kwargs)
    for env_id, (entry_point, kwargs) in OWN_ENVS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=entry_point, kwargs=kwargs)


register()

__all__ = [
    "ENVS",
    "HOPPING_DRAWS",
    "OWN_ENVS",
    "SPACE_DRAWS",
    "GaitPolicy",
    "HoppingGaitEnv",
    "SatelliteEnv",
    "SatellitePolicy",
    "VCCEnv",
    "VCCPolicy",
    "register",
]
