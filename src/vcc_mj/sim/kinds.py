"""The choices a run is built from, named once: the plant families and the servos' feed-forward.

Pure names (no numpy, no MuJoCo), so that the config, the CLI, the API and the sweeps validate
against the same tuples the plants accept.
"""

from __future__ import annotations

#: the two plant families a run can use: the reduced model or the MuJoCo multibody model
MODELS = ("reduced", "mujoco")
#: the MuJoCo servos' computed-torque feed-forward (:class:`~vcc_mj.sim.plants.mujoco.MujocoPlant`)
FEEDFORWARD = ("none", "backward", "predict")
