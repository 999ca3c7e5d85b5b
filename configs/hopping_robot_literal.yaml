# Hopping robot, Fig. 3, with the printed vectors read literally as q = (l, psi, theta):
# q(0) = (pi/6, 2, pi/3), q_r = (pi/2, 0, 0). This contradicts the text's l_r = 0 and starts with a
# waist speed of about -70 rad/s; kept for comparison (docs/reproduction.md).
scenario: hopping_robot_literal
description: "Hopping robot, paper Fig. 3 vectors read literally as (l, psi, theta): needs l_r = pi/2"
system: hopping_robot
params:
  M: 2.0        # body mass [kg]
  J: 0.6666666666666666  # body moment of inertia about its CG [kg m^2] (paper: 2/3)
  r: 1.0        # waist joint offset from the body CG [m]
  m1: 0.5       # point mass at the lower-leg tip [kg]
  m2: 0.1       # point mass at the upper-leg centre [kg]
  d: 1.0        # half length of the upper leg [m]
initial: {l: pi/6, psi: 2.0, theta: pi/3}   # [m, rad, rad]
target: {l: pi/2, psi: 0.0, theta: 0.0}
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
  u_max: 150         # actuator ctrlrange [m/s, rad/s]; this start needs psi_dot = -104.5
