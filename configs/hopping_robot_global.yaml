# Hopping robot of Section 3 turned from any posture to any posture (docs/global.md): the leg
# length l and the waist angle psi move one at a time along legs planned on the reduced model
# (stage 0 of the VCC law with joint references: no stage 1, so no singular curve on the way),
# chosen so that the model's body angle ends at theta_r + 2 pi k; after a plan the body angle is
# measured again and a correction (a small loop in the joints) is planned while
# |theta - theta_r| > theta_tol. The revolute psi's target is taken at its equivalent nearest the
# start, theta_r modulo 2 pi (target.whole_turns: true takes both literally, docs/global.md); l
# stays >= 0. Any start and target through
#   vcc-mj run hopping_robot_global --set initial.l=1.2 --set initial.psi=-2.5 --set target.theta=0
scenario: hopping_robot_global
description: "Hopping robot, any start to any target: planned joint legs and loops within 5 m/s, 5 rad/s"
system: hopping_robot
params:
  M: 2.0        # body mass [kg]
  J: 0.6666666666666666  # body moment of inertia about its CG [kg m^2] (paper: 2/3)
  r: 1.0        # waist joint offset from the body CG [m]
  m1: 0.5       # point mass at the lower-leg tip [kg]
  m2: 0.1       # point mass at the upper-leg centre [kg]
  d: 1.0        # half length of the upper leg [m]
initial: {l: pi/3, psi: 2.0, theta: pi/6}   # [m, rad, rad] the paper's start
target: {l: 0.0, psi: 0.0, theta: pi/2}     # [m, rad, rad] the paper's target
gains:
  # each leg decays like exp(-lambda t) to its tolerance once the speed bound lets it
  lambda1: 20.0  # [1/s] l legs
  lambda2: 40.0  # [1/s] > lambda1 (P1); not used (no stage 1)
  lambda3: 20.0  # [1/s] psi legs
schedule:
  kind: global
  N_tol: 1.0e-6    # [m, rad] the last leg of a plan ends with both joints within this
  move_tol: 1.0e-5 # [m, rad] the other legs end with both joints within this of their references
  theta_tol: 2.0e-5  # [rad] another (correction) plan while |theta - theta_r| > theta_tol
  max_cycles: 6    # the first plan and up to 5 corrections
  max_turns: 3     # most whole turns of psi in a plan
  loop_size: 0.3   # [m or rad] first-joint excursion of a loop (and x 1/2, 2, 4)
  u_limit: 4.9     # [m/s, rad/s] joint-speed bound: MuJoCo's servos overshoot it slightly, so
                   # 4.9 keeps the measured joint speeds below 5 (mujoco.u_max = 10)
simulation:
  T: 30.0        # [s]
  rtol: 1.0e-10
  atol: 1.0e-12
  output_dt: 0.005
mujoco:
  timestep: 5.0e-5   # [s] RK4 (docs/physics.md)
  integrator: RK4
  control_rate: 1000 # [Hz]
  kv: 1000           # [N s/m, N m s/rad] as configs/hopping_robot.yaml
  u_max: 10          # [m/s, rad/s] actuator ctrlrange; the schedule keeps |u| <= u_limit
tolerance:
  theta: 1.0e-4      # [rad] converged: |theta - theta_r| (wrapped) within this ...
  joints: 1.0e-4     # [m, rad] ... and every joint within this at the end of the run
