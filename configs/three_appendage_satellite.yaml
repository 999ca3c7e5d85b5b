# The three-appendage satellite (assets/robots/three_appendage_satellite/): a 10 kg cube on a
# free joint with three single-hinge appendages on non-parallel axes, the smallest spatial
# example. A quarter turn about the body's x axis by joint loops, re-planned from the measured
# attitude (docs/spatial.md). The attitude forms as in configs/two_arm_satellite.yaml.
#   vcc-mj run three_appendage_satellite --model mujoco
scenario: three_appendage_satellite
description: "Three-appendage satellite on a free joint: a quarter turn about x, re-planned"
system: three_appendage_satellite
initial:
  attitude: [0, 0, 0]    # a rotation vector [rad]: the identity
  hinge1: 0.3            # [rad] |hinge| <= 1.3
  hinge2: -0.2
  hinge3: 0.1
target:
  attitude: {axis: [1, 0, 0], angle: pi/2}
  hinge1: 0.0
  hinge2: 0.0
  hinge3: 0.0
planner:
  u_max: 1.8
  accel: 20.0
  max_plans: 4
simulation:
  T: 120.0
mujoco:
  timestep: 5.0e-5
  integrator: RK4
  kv: 200
tolerance:
  attitude: 1.0e-4
  joints: 1.0e-4
