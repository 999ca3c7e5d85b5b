# The two-arm satellite (assets/robots/two_arm_satellite/): a 20 kg cube on a free joint with
# two yaw-pitch arms. Its attitude is a unit quaternion; the spatial planner (legs and loops in
# joint space whose holonomy is solved on the reduced model fitted from MuJoCo) turns it from
# any attitude to any other and re-plans from the measured attitude until the geodesic error is
# within tolerance (docs/spatial.md). Here: a half turn about the body's z axis.
#   vcc-mj run two_arm_satellite --model mujoco
#   vcc-mj run two_arm_satellite --set "target.attitude=[0.5, 0.5, 0.5, 0.5]"
# An attitude is a unit quaternion [w, x, y, z] (normalised if within 1e-6 of unit norm,
# refused otherwise), a rotation vector [x, y, z] [rad] or {axis: [x, y, z], angle: a} [rad].
scenario: two_arm_satellite
description: "Two-arm satellite on a free joint: a half turn about z by joint loops, re-planned"
system: two_arm_satellite
initial:
  attitude: [1, 0, 0, 0]
  yaw1: 0.2       # [rad] |yaw| <= 1.4
  pitch1: -0.3    # [rad] |pitch| <= 1.5
  yaw2: -0.4
  pitch2: 0.5
target:
  attitude: {axis: [0, 0, 1], angle: pi}
  yaw1: 0.0       # [rad] within the ranges less planner.margin
  pitch1: 0.0
  yaw2: 0.0
  pitch2: 0.0
planner:
  u_max: 1.8      # [rad/s] joint-speed bound of the plans (the servos' ctrlrange is 4)
  accel: 20.0     # [rad/s^2] every segment from rest to rest within this
  max_plans: 4    # the first plan and up to 3 re-plans from the measured attitude
  margin: 0.05    # [rad] kept from every joint limit
  library: 256    # random loop shapes Newton starts from
  seed: 0
  settle: 0.3     # [s] held at the target joints after each plan
  k_p: 100.0      # [1/s] set point u = phi_ref_dot + k_p (phi_ref - phi)
simulation:
  T: 120.0        # [s] the longest manoeuvre (every plan's time and settle included)
  output_dt: 0.01
mujoco:
  timestep: 5.0e-5   # [s] RK4, kv 200: chosen by measurement (docs/physics.md, two_arm_satellite)
  integrator: RK4
  control_rate: 1000 # [Hz]
  kv: 200            # [N m s/rad]
tolerance:
  attitude: 1.0e-4   # [rad] geodesic error from the target attitude
  joints: 1.0e-4     # [rad] every joint
