# A planar space robot beyond the paper (assets/robots/capsule_space_robot/): capsule arms with
# distributed mass, off-centre shoulders, an off-centre payload. No params: the physics is the
# MJCF file's, and the reduced model (a, b, c, F, N, D) is derived from it by MuJoCo
# (docs/any_robot.md). The schedule is the one that converges on the paper's space robot
# (configs/space_robot_converged.yaml): event-switched VCC cycles within 5 rad/s.
scenario: capsule_space_robot
description: "Capsule-arm space robot from its MJCF (system: mjcf), event-switched VCC cycles"
system: mjcf
mjcf:
  path: assets/robots/capsule_space_robot/scene.xml
  base: [base_x, base_y, yaw]          # x slide, y slide, hinge (theta)
  actuated: [shoulder1, shoulder2]     # H fixes shoulder1 (eq. 51); shoulder2 is N
initial: {shoulder1: 0.6*pi, shoulder2: 0.0, theta: -0.1*pi}   # [rad]
target: {shoulder1: 0.5*pi, shoulder2: -0.5*pi, theta: 0.0}
gains:
  lambda1: 10.0  # [1/s]
  lambda2: 20.0  # [1/s] > lambda1 (P1)
  lambda3: 6.0   # [1/s]
schedule:
  kind: cycles
  H_tol: 5.0e-5    # [rad] stage 1 ends once |shoulder1 - shoulder1_r| <= H_tol ...
  F_tol: 1.0e-5    # [rad] ... and |F - F0| <= F_tol
  Ts_max: 12.0     # [s] longest stage 1
  N_tol: 1.0e-6    # [rad] stage 2 of a cycle ends once |shoulder2 - shoulder2_r| <= N_tol
  theta_tol: 1.0e-5  # [rad] another cycle if |theta - theta_r| is above this
  max_cycles: 3
  departure: 0.05  # [rad] departure motion that starts a new cycle
  u_limit: 5.0     # [rad/s] joint-speed bound (uniform input scaling), below mujoco.u_max
simulation:
  T: 25.0        # [s]
  rtol: 1.0e-10
  atol: 1.0e-12
  output_dt: 0.005
mujoco:
  timestep: 2.0e-5   # [s] RK4; at 5e-5 the servos' response to the stage switch (u2 from
                     # +5 to -5 rad/s in one instant, time constant I/kv ~ 1e-4 s) costs
                     # more momentum drift than 1e-5 (docs/any_robot.md measures both)
  integrator: RK4
  control_rate: 1000 # [Hz]
  kv: 2000           # [N m s/rad] stiff servos, as configs/space_robot_converged.yaml
  u_max: 10          # [rad/s] actuator ctrlrange; the schedule keeps |u| <= u_limit = 5
tolerance:
  theta: 1.0e-4      # [rad] the issue's bar for this robot
  joints: 1.0e-3
