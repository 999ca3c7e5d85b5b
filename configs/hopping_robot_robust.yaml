# Hopping robot of Section 3 (paper start and target, read as (theta, psi, l) like
# configs/hopping_robot.yaml) with a schedule that also converges when the simulated robot is not
# the controller's model (plant.params): configs/hopping_robot_converged.yaml with faster gains
# plus
#   * anti-windup of stage 1: it also ends when F stops following its decay model or when the
#     zero dynamics N (psi) has wound a full turn;
#   * after the first VCC cycle, loops in the joints planned on the model's holonomy: the body
#     angle error is re-measured at the target and each loop removes most of it.
# Why each value is what it is: docs/robustness.md ("A controller that survives a real plant").
scenario: hopping_robot_robust
description: "Hopping robot, paper start/target, VCC cycle + holonomy loops, for a +-10 % plant"
system: hopping_robot
params:
  M: 2.0        # body mass [kg]
  J: 0.6666666666666666  # body moment of inertia about its CG [kg m^2] (paper: 2/3)
  r: 1.0        # waist joint offset from the body CG [m]
  m1: 0.5       # point mass at the lower-leg tip [kg]
  m2: 0.1       # point mass at the upper-leg centre [kg]
  d: 1.0        # half length of the upper leg [m]
initial: {l: pi/3, psi: 2.0, theta: pi/6}   # [m, rad, rad]
target: {l: 0.0, psi: 0.0, theta: pi/2}
gains:
  # twice configs/hopping_robot_converged.yaml: every leg of a loop decays like exp(-lambda t)
  # to its tolerance, and a loop costs 4-5 s instead of 8-9 s
  lambda1: 6.0   # [1/s]
  lambda2: 12.0  # [1/s] > lambda1 (P1, eq. 46)
  lambda3: 6.0   # [1/s]
schedule:
  kind: cycles
  H_tol: 1.0e-6    # [m] stage 1 ends once |l - l_r| <= H_tol ...
  F_tol: 1.0e-6    # [rad] ... and |F - F0| <= F_tol
  Ts_max: 12.0     # [s] longest stage 1
  # anti-windup: on a plant 10 % off the model, F computed on the model is not invariant at
  # l = 0, and stage 1 may never converge
  F_growth_max: 2.0       # stage 1 ends once |F - F0| / |H|^(lambda2/lambda1) has doubled
  N_excursion_max: 2*pi   # [rad] ... or once psi has turned a full turn from its start
  N_tol: 1.0e-6    # [rad] stage 2 ends once |psi - psi_r| <= N_tol (and |H| <= H_tol)
  theta_tol: 1.0e-4  # [rad] another loop while |theta - theta_r| > theta_tol (< tolerance.theta)
  max_cycles: 15   # the first VCC cycle and up to 14 loops
  # loops: l out to loop_size (l >= 0: one side only) with psi held, psi by the planned travel
  # at that l (stage 1 with a very fast lambda2, re-timed to u_limit), l back, psi back
  # (stage 2); the travel makes the model's body angle end at theta_r
  loop_size: 0.6        # [m]
  loop_max_travel: 30.0 # [rad] longest psi travel of a loop
  departure: 0.1   # [m] not used with loop_size
  u_limit: 5.0     # [m/s, rad/s] joint-speed bound (uniform input scaling), below mujoco.u_max
simulation:
  T: 40.0        # [s]
  rtol: 1.0e-10
  atol: 1.0e-12
  output_dt: 0.005
mujoco:
  timestep: 5.0e-5   # [s] RK4 (docs/physics.md)
  integrator: RK4
  control_rate: 1000 # [Hz]
  kv: 1000           # [N s/m, N m s/rad] as configs/hopping_robot.yaml
  u_max: 10          # [m/s, rad/s] actuator ctrlrange; the schedule keeps |u| <= u_limit = 5
  # the plain velocity servo this design was made and accepted with (docs/robustness.md),
  # written out so that a future default servo (docs/physics.md, "Servo fidelity") leaves it
  ki: 0              # [N m/rad or N/m] no integral part
  feedforward: none  # no computed-torque feed-forward
tolerance:
  theta: 1.0e-3      # [rad] converged: |theta - theta_r| within this ...
  joints: 1.0e-3     # [m, rad] ... and every joint within this at the end of the run
