# A planar space robot with three actuated joints (assets/robots/three_joint_space_robot/): a
# two-link arm (shoulder1, elbow1) and a one-link arm (shoulder2) on a box body, every link a
# capsule with distributed mass. No params: the physics is the MJCF file's, and the momentum map
# L = a theta_dot + sum_j b_j phi_j_dot is fitted from MuJoCo (docs/any_robot.md). VCC's stage 1
# is the paper's two-input law, so a robot with more joints turns by the global schedule
# (docs/global.md): legs that move one joint at a time, planned on the model for every pair of
# joints (the third goes straight to its target), re-planned from the measured state. Any start
# and target through
#   vcc-mj run three_joint_space_robot --set initial.elbow1=1.0 --set target.theta=pi
scenario: three_joint_space_robot
description: "Three-joint space robot from its MJCF (system: mjcf): planned joint legs and loops within 5 rad/s"
system: mjcf
mjcf:
  path: assets/robots/three_joint_space_robot/scene.xml
  base: [base_x, base_y, yaw]                # x slide, y slide, hinge (theta)
  actuated: [shoulder1, elbow1, shoulder2]   # the three arm hinges
initial: {shoulder1: 0.3*pi, elbow1: 0.4*pi, shoulder2: -0.2*pi, theta: -0.1*pi}   # [rad]
target: {shoulder1: -0.2*pi, elbow1: 0.1*pi, shoulder2: 0.3*pi, theta: 0.5*pi}
gains:
  # each leg decays like exp(-lambda t) to its tolerance once the speed bound lets it
  lambda1: 20.0  # [1/s] shoulder1 legs
  lambda2: 40.0  # [1/s] not used (no stage 1)
  lambda3: 20.0  # [1/s] elbow1 and shoulder2 legs
schedule:
  kind: global
  N_tol: 1.0e-6    # [rad] the last leg of a plan ends with every joint within this
  move_tol: 1.0e-5 # [rad] the other legs end with every joint within this of its reference
  theta_tol: 2.0e-5  # [rad] another (correction) plan while |theta - theta_r| > theta_tol
  max_cycles: 6    # the first plan and up to 5 corrections
  max_turns: 3     # most whole turns of a joint in a plan
  loop_size: 0.6   # [rad] first-joint excursion of a loop plan (and x 1/2, 2, 4)
  u_limit: 4.9     # [rad/s] joint-speed bound, below mujoco.u_max
simulation:
  T: 40.0        # [s]
  rtol: 1.0e-10
  atol: 1.0e-12
  output_dt: 0.005
mujoco:
  timestep: 5.0e-5   # [s] RK4
  integrator: RK4
  control_rate: 1000 # [Hz]
  kv: 200            # [N m s/rad] h kv / I_min = 0.9 (I_min = 0.011 kg m^2: the softest
                     # mode of the joints' effective inertia; RK4 is unstable above 2.8)
  u_max: 10          # [rad/s] actuator ctrlrange; the schedule keeps |u| <= u_limit
  ki: 3.0e+4         # [N m/rad] integral part (ki / kv = 150/s, as configs/space_robot.yaml)
  feedforward: backward  # M_eff u_dot + c_eff, u_dot from the last two set points
tolerance:
  theta: 1.0e-4      # [rad] converged: |theta - theta_r| (wrapped) within this ...
  joints: 1.0e-4     # [rad] ... and every joint (wrapped) within this at the end of the run
