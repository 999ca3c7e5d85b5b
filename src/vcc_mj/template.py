"""``vcc-mj init NAME``: a commented config to start from, with every required field.

For the paper's robots the template is the bundled ``<robot>_global`` config (any start to any
target, docs/global.md) under the new name. For ``--robot mjcf --mjcf FILE`` it is written from
the file: the planar base (the x slide, the y slide and the hinge of the body under the world)
and the two other joints, the actuated ones, so that only the start and the target are left to
edit (docs/any_robot.md).
"""

from __future__ import annotations

import re
from pathlib import Path

from . import robots
from .config import bundled_config, validate
from .errors import ConfigError

#: the robots ``init`` writes a template for
ROBOTS = ("space_robot", "hopping_robot", "mjcf")


def _planar_joints(path: Path) -> tuple[list[str], list[str], dict[str, tuple[float, float]]]:
    """(base [x slide, y slide, hinge], actuated [2 joints], ranges of limited joints)."""
    import mujoco

    from .multibody.mjcf import resolve_path

    p = resolve_path(path)
    try:
        model = mujoco.MjModel.from_xml_path(str(p))
    except Exception as exc:  # MuJoCo's parser: ValueError with the XML position
        raise ConfigError(f"--mjcf {str(path)!r}: MuJoCo cannot load the file: {exc}") from None
    names = [
        mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or "" for j in range(model.njnt)
    ]
    kinds = [int(t) for t in model.jnt_type]
    if int(mujoco.mjtJoint.mjJNT_FREE) in kinds:
        raise ConfigError(
            f"--mjcf {str(path)!r}: the base is a free joint (spatial, 6 degrees of freedom); a "
            "planar robot's base is a slide along x, a slide along y and a hinge about z on the "
            "body under the worldbody (docs/any_robot.md)"
        )
    roots = [j for j in range(model.njnt) if model.body_parentid[model.jnt_bodyid[j]] == 0]
    base_body = {int(model.jnt_bodyid[j]) for j in roots}
    slide, hinge = int(mujoco.mjtJoint.mjJNT_SLIDE), int(mujoco.mjtJoint.mjJNT_HINGE)
    if len(base_body) != 1 or [kinds[j] for j in roots] != [slide, slide, hinge]:
        found = ", ".join(f"{names[j] or '#' + str(j)} ({kinds[j]})" for j in roots) or "none"
        raise ConfigError(
            f"--mjcf {str(path)!r}: expected the planar base as three joints of the body under "
            f"the worldbody: a slide along x, a slide along y, a hinge about z (found: {found})"
        )
    actuated = [j for j in range(model.njnt) if j not in roots]
    if len(actuated) != 2 or not all(names[j] for j in roots + actuated):
        raise ConfigError(
            f"--mjcf {str(path)!r}: expected two named joints besides the base, the actuated "
            f"ones; the file has {len(actuated)}: "
            + (", ".join(names[j] or f"#{j}" for j in actuated) or "none")
        )
    ranges = {
        names[j]: (float(model.jnt_range[j, 0]), float(model.jnt_range[j, 1]))
        for j in actuated
        if model.jnt_limited[j]
    }
    return [names[j] for j in roots], [names[j] for j in actuated], ranges


def _mjcf_template(name: str, mjcf: str) -> str:
    base, act, ranges = _planar_joints(Path(mjcf))
    a1, a2 = act

    def start(j: str) -> str:  # inside the joint's range: its middle if 0 is not
        lo, hi = ranges.get(j, (-1.0, 1.0))
        return "0.0" if lo <= 0.0 <= hi else f"{0.5 * (lo + hi):.6g}"

    pose = f"{{{a1}: {start(a1)}, {a2}: {start(a2)}, theta: 0.0}}"
    return f"""\
# VCC config for a planar free-floating robot (system: mjcf, docs/any_robot.md), written by
# `vcc-mj init` from {mjcf}.
# Edit the two lines marked EDIT (the start and the target), then
#   vcc-mj check {name}.yaml && vcc-mj run {name}.yaml --model mujoco
# The schedule moves the joints one at a time along legs planned on the reduced model that
# MuJoCo derives from the file (docs/global.md): any start to any target, no singular curves.
scenario: {name}
description: "{name}: a planar free-floating robot from its MJCF, planned joint legs"
system: mjcf
mjcf:
  path: {mjcf}
  base: [{", ".join(base)}]   # x slide, y slide, hinge (theta): the planar floating base
  actuated: [{a1}, {a2}]   # the joints VCC drives: H = {a1} - its target; N = {a2}
initial: {pose}   # EDIT: the start [rad; m for a slide]
target: {pose}   # EDIT: the target [rad; m for a slide]
gains:
  lambda1: 20.0  # [1/s] {a1} legs decay like exp(-lambda1 t) once the speed bound lets them
  lambda2: 40.0  # [1/s] > lambda1 (the paper's P1); not used by the global schedule
  lambda3: 20.0  # [1/s] {a2} legs
schedule:
  kind: global     # joint legs planned on the model, then corrections (docs/global.md)
  N_tol: 1.0e-6    # [rad or m] the last leg ends with both joints within this
  move_tol: 1.0e-5 # [rad or m] the other legs end with both joints within this
  theta_tol: 2.0e-5  # [rad] another (correction) plan while |theta - theta_r| > theta_tol
  max_cycles: 6    # the first plan and up to 5 corrections
  max_turns: 3     # most whole turns of a joint in a plan
  loop_size: 0.6   # [rad or m] first-joint excursion of a correction loop
  u_limit: 4.9     # [rad/s or m/s] joint-speed bound, below mujoco.u_max
simulation:
  T: 30.0          # [s] length of the run
  output_dt: 0.005 # [s] trajectory sample spacing
mujoco:
  timestep: 2.0e-5   # [s] RK4; keep timestep * kv / (joint inertia) below ~2.8 (docs/physics.md)
  integrator: RK4
  control_rate: 1000 # [Hz] a whole number of timesteps per control period
  kv: 2000           # [N m s/rad] velocity-servo gain of the actuated joints
  u_max: 10          # [rad/s] actuator ctrlrange
tolerance:
  theta: 1.0e-4      # [rad] converged: |theta - theta_r| (wrapped) within this ...
  joints: 1.0e-4     # [rad or m] ... and every joint within this at the end of the run
"""


def config_template(name: str, robot: str = "space_robot", mjcf: str | None = None) -> str:
    """The text of a commented config named ``name`` for ``robot``; it validates as it is.

    Parameters
    ----------
    name
        the scenario's name (letters, digits, ``_``, ``-``).
    robot
        ``space_robot``, ``hopping_robot`` or ``mjcf``.
    mjcf
        the MJCF file of a ``mjcf`` robot (the robot or its scene).

    Raises
    ------
    ConfigError
        a bad name, robot or file, in the command line's words.
    """
    if not re.fullmatch(r"[A-Za-z0-9_][A-Za-z0-9_.-]*", name):
        raise ConfigError(f"init {name!r}: a name of letters, digits, '_', '-' and '.'")
    if robot not in ROBOTS:
        raise ConfigError(f"--robot {robot!r}: choose one of {', '.join(ROBOTS)}")
    from_file = robots.get(robot).from_mjcf
    if from_file != (mjcf is not None):
        raise ConfigError("--robot mjcf needs --mjcf FILE, and --mjcf needs --robot mjcf")
    if from_file:
        text = _mjcf_template(name, str(mjcf))
    else:
        src = bundled_config(f"{robot}_global").read_text()
        header = (
            f"# {name}: written by `vcc-mj init` from the bundled {robot}_global config; edit "
            "initial: and target:, then\n"
            f"#   vcc-mj check {name}.yaml && vcc-mj run {name}.yaml --model mujoco\n"
        )
        text = header + re.sub(r"(?m)^scenario: .*$", f"scenario: {name}", src, count=1)
    import yaml

    validate(yaml.safe_load(text))  # the template is a valid config as it is
    return text


__all__ = ["ROBOTS", "config_template"]
