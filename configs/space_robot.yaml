# Space robot of Section 4, Figs. 5-7.
scenario: space_robot
description: "Two-arm space robot (eqs. 50-55), paper Figs. 6-7"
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
  lambda1: 3.0   # [1/s]
  lambda2: 6.0   # [1/s] > lambda1 (P1)
  lambda3: 6.0   # [1/s]
schedule:
  kind: fixed
  Ts: 0.5        # [s]
simulation:
  T: 4.0         # [s]
  rtol: 1.0e-10
  atol: 1.0e-12
  output_dt: 0.005
mujoco:
  timestep: 5.0e-5   # [s] RK4; chosen by measurement (docs/physics.md)
  integrator: RK4
  control_rate: 1000 # [Hz]
  kv: 500            # velocity-servo gain [N m s/rad] (docs/physics.md)
  u_max: 100         # actuator ctrlrange [rad/s]; the paper start needs psi2_dot = 65.7
  # the servo that tracks the reduced model's joint paths (docs/physics.md, "Servo fidelity"):
  # a PI servo (ki / kv = 600 1/s) with MuJoCo's own computed-torque feed-forward
  ki: 3.0e+5         # [N m/rad or N/m] integral part
  feedforward: backward  # M_eff u_dot + c_eff, u_dot from the last two set points
