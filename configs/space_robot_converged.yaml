# Space robot of Section 4 (paper start and target, Figs. 5-7) with a schedule that converges:
# stage 1 until |H| and |F - F0| are small instead of the paper's fixed Ts = 0.5 s, repeated VCC
# cycles if the body angle is still off, and every joint speed bounded by uniform input scaling.
# Why each value is what it is: docs/studies.md ("A schedule that converges").
scenario: space_robot_converged
description: "Two-arm space robot, paper start/target, event-switched VCC cycles within 5 rad/s"
system: space_robot
params:
  J: 1.0        # body moment of inertia about its CG [kg m^2]
  M: 5.0        # body mass [kg]
  m1: 3.0       # point mass at the tip of arm 1 [kg]
  m2: 3.5       # point mass at the tip of arm 2 [kg]
  l1: 0.3       # length of arm 1 [m]
  l2: 0.35      # length of arm 2 [m]
  r: 0.18       # arm joint offset from the body CG [m]
initial: {psi1: -0.65*pi, psi2: 0.25*pi, theta: -0.08*pi}   # [rad]
target: {psi1: -0.45*pi, psi2: 0.45*pi, theta: 0.0}
gains:
  # fast decay models; u_limit below makes the law move at most 5 rad/s, so these only decide
  # the path (and lambda1 holds H = 0 stiffly in stage 2 against the servos' tracking error)
  lambda1: 10.0  # [1/s]
  lambda2: 20.0  # [1/s] > lambda1 (P1)
  lambda3: 6.0   # [1/s]
schedule:
  kind: cycles
  H_tol: 2.0e-4    # [rad] stage 1 ends once |psi1 - psi1r| <= H_tol ...
  F_tol: 1.0e-5    # [rad] ... and |F - F0| <= F_tol; the final theta error is ~0.2 H_tol
  Ts_max: 12.0     # [s] longest stage 1
  N_tol: 1.0e-6    # [rad] stage 2 of a cycle ends once |psi2 - psi2r| <= N_tol (and |H| <= H_tol)
  theta_tol: 1.0e-5  # [rad] another cycle if |theta - theta_r| is above this (and time is left)
  max_cycles: 3
  departure: 0.05  # [rad] |psi1 - psi1r| of the departure motion that starts a new cycle
  u_limit: 5.0     # [rad/s] joint-speed bound (uniform input scaling), below mujoco.u_max
simulation:
  T: 20.0        # [s]
  rtol: 1.0e-10
  atol: 1.0e-12
  output_dt: 0.005
mujoco:
  timestep: 5.0e-5   # [s] RK4 (docs/physics.md); h kv / I_eff = 0.7 < 2.8 (RK4's limit)
  integrator: RK4
  control_rate: 1000 # [Hz]
  kv: 2000           # [N m s/rad] stiff servos: their tracking error keeps stage 1 from
                     # reaching |H| = 2e-4 at kv = 500 (docs/studies.md)
  u_max: 10          # [rad/s] actuator ctrlrange; the schedule keeps |u| <= u_limit = 5
  # the servo that tracks the reduced model's joint paths (docs/physics.md, "Servo fidelity"):
  # a PI servo (ki / kv = 600 1/s) with MuJoCo's own computed-torque feed-forward
  ki: 1.2e+6         # [N m/rad or N/m] integral part
  feedforward: backward  # M_eff u_dot + c_eff, u_dot from the last two set points
