# Space robot of Section 4 turned from any posture to any posture (docs/global.md): the joints
# move one at a time along legs planned on the reduced model (stage 0 of the VCC law with joint
# references: no stage 1, so no D = 0 singular curve on the way), chosen so that the model's body
# angle ends at theta_r + 2 pi k; after a plan the body angle is measured again and a correction
# (a small loop in the joints) is planned while |theta - theta_r| > theta_tol. Revolute joint
# targets are taken at their equivalent nearest the start, theta_r modulo 2 pi (unless
# target.whole_turns asks for them literally, docs/global.md). Any start and target through
#   vcc-mj run space_robot_global --set initial.psi1=2.5 --set target.theta=pi
scenario: space_robot_global
description: "Two-arm space robot, any start to any target: planned joint legs and loops within 5 rad/s"
system: space_robot
params:
  J: 1.0        # body moment of inertia about its CG [kg m^2]
  M: 5.0        # body mass [kg]
  m1: 3.0       # point mass at the tip of arm 1 [kg]
  m2: 3.5       # point mass at the tip of arm 2 [kg]
  l1: 0.3       # length of arm 1 [m]
  l2: 0.35      # length of arm 2 [m]
  r: 0.18       # arm joint offset from the body CG [m]
initial: {psi1: -0.65*pi, psi2: 0.25*pi, theta: -0.08*pi}   # [rad] the paper's start
target: {psi1: -0.45*pi, psi2: 0.45*pi, theta: 0.0}         # [rad] the paper's target
gains:
  # the legs decay like exp(-lambda t) to their tolerance once the speed bound lets them:
  # fast rates keep each leg's tail short (ln(u_limit / (lambda move_tol)) / lambda = 0.5 s)
  lambda1: 20.0  # [1/s] psi1 legs
  lambda2: 40.0  # [1/s] > lambda1 (P1); not used (no stage 1)
  lambda3: 20.0  # [1/s] psi2 legs
schedule:
  kind: global
  N_tol: 1.0e-6    # [rad] the last leg of a plan ends with both joints within this
  move_tol: 1.0e-5 # [rad] the other legs end with both joints within this of their references
  theta_tol: 2.0e-5  # [rad] another (correction) plan while |theta - theta_r| > theta_tol
  max_cycles: 6    # the first plan and up to 5 corrections
  max_turns: 3     # most whole turns of a joint in a plan (each turns the body 0.8-1.3 rad)
  loop_size: 0.6   # [rad] first-joint excursion of a loop plan (and x 1/2, 2, 4)
  u_limit: 4.9     # [rad/s] joint-speed bound: MuJoCo's servos overshoot it by ~5e-4 rad/s, so 4.9 keeps
                   # the measured joint speeds below 5 rad/s (mujoco.u_max = 10)
simulation:
  T: 30.0        # [s]
  rtol: 1.0e-10
  atol: 1.0e-12
  output_dt: 0.005
mujoco:
  timestep: 5.0e-5   # [s] RK4 (docs/physics.md); h kv / I_eff = 0.7 < 2.8 (RK4's limit)
  integrator: RK4
  control_rate: 1000 # [Hz]
  kv: 2000           # [N m s/rad] stiff servos, as configs/space_robot_converged.yaml
  u_max: 10          # [rad/s] actuator ctrlrange; the schedule keeps |u| <= u_limit
tolerance:
  theta: 1.0e-4      # [rad] converged: |theta - theta_r| (wrapped) within this ...
  joints: 1.0e-4     # [rad] ... and every joint (wrapped) within this at the end of the run
