# The hopping robot in a real hop (docs/global.md, "One flight"): gravity on in MuJoCo
# (9.81 m/s^2 along -y, the vertical of the plane of motion), the robot leaves the ground with
# the vertical centre-of-mass speed g duration / 2 that brings its centre of mass back to the
# take-off height flight.duration = 1 s later (no ground model: the run ends at touchdown), and
# turns from the paper's start to the paper's landing posture within the flight. Uniform gravity
# exerts no torque about the centre of mass, so the controller is the zero-gravity one:
# configs/hopping_robot_global.yaml with a faster joint-speed bound and faster legs.
scenario: hopping_robot_hop
description: "Hopping robot in a 1 s flight under gravity: paper start to landing posture before touchdown"
system: hopping_robot
params:
  M: 2.0        # body mass [kg]
  J: 0.6666666666666666  # body moment of inertia about its CG [kg m^2] (paper: 2/3)
  r: 1.0        # waist joint offset from the body CG [m]
  m1: 0.5       # point mass at the lower-leg tip [kg]
  m2: 0.1       # point mass at the upper-leg centre [kg]
  d: 1.0        # half length of the upper leg [m]
initial: {l: pi/3, psi: 2.0, theta: pi/6}   # [m, rad, rad] the paper's start (take-off posture)
target: {l: 0.0, psi: 0.0, theta: pi/2}     # [m, rad, rad] the paper's target (landing posture)
flight:
  duration: 1.0    # [s] take-off to touchdown (centre of mass back at its take-off height)
  gravity: 9.81    # [m/s^2]
  forward_speed: 1.0  # [m/s] horizontal speed at take-off: a hop forward (the video's parabola)
gains:
  lambda1: 40.0  # [1/s] l legs: short exponential tails (0.15 s to move_tol at u_limit)
  lambda2: 80.0  # [1/s] > lambda1 (P1); not used (no stage 1)
  lambda3: 40.0  # [1/s] psi legs
schedule:
  kind: global
  N_tol: 1.0e-5    # [m, rad] the last leg ends with both joints within this
  move_tol: 1.0e-4 # [m, rad] the other legs end with both joints within this of their references
  theta_tol: 1.0e-4  # [rad] a correction plan while |theta - theta_r| > theta_tol (if it fits)
  max_cycles: 3
  max_turns: 2
  loop_size: 0.3   # [m or rad]
  u_limit: 9.8     # [m/s, rad/s] joint-speed bound (the servos overshoot it by ~0.1 %)
simulation:
  T: 1.0         # [s] = flight.duration: the run ends at touchdown
  rtol: 1.0e-10
  atol: 1.0e-12
  output_dt: 0.002
mujoco:
  timestep: 5.0e-5   # [s] RK4 (docs/physics.md)
  integrator: RK4
  control_rate: 1000 # [Hz]
  kv: 1000           # [N s/m, N m s/rad] as configs/hopping_robot.yaml
  u_max: 15          # [m/s, rad/s] actuator ctrlrange above u_limit
tolerance:
  theta: 1.0e-3      # [rad] at touchdown |theta - theta_r| within this ...
  joints: 1.0e-3     # [m, rad] ... and the joints within this
