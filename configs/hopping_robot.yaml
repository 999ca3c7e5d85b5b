# Hopping robot of Section 3, Fig. 3. The paper prints q(0) = (pi/6, 2, pi/3) and
# q_r = (pi/2, 0, 0) for q = (l, psi, theta) together with "l_r = 0"; that only fits if the vectors
# are read in the order (theta, psi, l): theta(0) = pi/6, psi(0) = 2, l(0) = pi/3 and
# theta_r = pi/2, psi_r = 0, l_r = 0. The literal reading is configs/hopping_robot_literal.yaml;
# docs/reproduction.md explains the choice.
scenario: hopping_robot
description: "Hopping robot in flight (eqs. 33-49), paper Fig. 3, read as (theta, psi, l)"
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
  lambda1: 1.0   # [1/s]
  lambda2: 4.0   # [1/s] > lambda1 (P1, eq. 46)
  lambda3: 4.0   # [1/s]
schedule:
  kind: fixed
  Ts: 0.2        # [s]
simulation:
  T: 8.0         # [s]; lambda1 = 1 needs ~8 s for l to settle below 1e-3 m
  rtol: 1.0e-10
  atol: 1.0e-12
  output_dt: 0.005
mujoco:
  timestep: 5.0e-5   # [s] RK4; chosen by measurement (docs/physics.md)
  integrator: RK4
  control_rate: 1000 # [Hz]
  kv: 1000           # velocity-servo gain [N s/m, N m s/rad] (docs/physics.md)
  u_max: 50          # actuator ctrlrange [m/s, rad/s]
  # the servo that tracks the reduced model's joint paths (docs/physics.md, "Servo fidelity"):
  # a PI servo (ki / kv = 600 1/s) with MuJoCo's own computed-torque feed-forward
  ki: 3.0e+5         # [N m/rad or N/m] integral part
  feedforward: backward  # M_eff u_dot + c_eff, u_dot from the last two set points
