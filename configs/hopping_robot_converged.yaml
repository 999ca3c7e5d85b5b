# Hopping robot of Section 3 (paper start and target, read as (theta, psi, l) like
# configs/hopping_robot.yaml) with a schedule that converges: stage 1 until |H| and |F - F0| are
# small instead of the paper's Ts = 0.2 s (where l is still 0.86 m), repeated VCC cycles if the
# body angle is still off, and every joint speed bounded by uniform input scaling.
# Why each value is what it is: docs/studies.md ("A schedule that converges").
scenario: hopping_robot_converged
description: "Hopping robot, paper start/target, event-switched VCC cycles within 5 m/s, 5 rad/s"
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
  lambda1: 3.0   # [1/s] the paper's 1/s needs 14 s for |l| to reach 1e-6 m; 3/s needs 4.6 s
  lambda2: 6.0   # [1/s] > lambda1 (P1, eq. 46)
  lambda3: 4.0   # [1/s]
schedule:
  kind: cycles
  H_tol: 1.0e-6    # [m] stage 1 ends once |l - l_r| <= H_tol ...
  F_tol: 1.0e-6    # [rad] ... and |F - F0| <= F_tol
  Ts_max: 12.0     # [s] longest stage 1
  N_tol: 1.0e-6    # [rad] stage 2 of a cycle ends once |psi - psi_r| <= N_tol (and |H| <= H_tol)
  theta_tol: 1.0e-5  # [rad] another cycle if |theta - theta_r| is above this (and time is left)
  max_cycles: 3
  departure: 0.1   # [m] l of the departure motion that starts a new cycle (l >= 0: extended)
  u_limit: 5.0     # [m/s, rad/s] joint-speed bound (uniform input scaling), below mujoco.u_max
simulation:
  T: 20.0        # [s]
  rtol: 1.0e-10
  atol: 1.0e-12
  output_dt: 0.005
mujoco:
  timestep: 5.0e-5   # [s] RK4 (docs/physics.md)
  integrator: RK4
  control_rate: 1000 # [Hz]
  kv: 1000           # [N s/m, N m s/rad] as configs/hopping_robot.yaml
  u_max: 10          # [m/s, rad/s] actuator ctrlrange; the schedule keeps |u| <= u_limit = 5
  # the servo that tracks the reduced model's joint paths (docs/physics.md, "Servo fidelity"):
  # a PI servo (ki / kv = 600 1/s) with MuJoCo's own computed-torque feed-forward
  ki: 3.0e+5         # [N m/rad or N/m] integral part
  feedforward: backward  # M_eff u_dot + c_eff, u_dot from the last two set points
