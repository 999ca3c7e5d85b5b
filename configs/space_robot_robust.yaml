# Space robot of Section 4 (paper start and target) with a schedule that also converges when the
# simulated robot is not the controller's model (plant.params), carries a little angular momentum
# or reads noisy sensors: configs/space_robot_converged.yaml plus
#   * anti-windup of stage 1: it also ends when F stops following its decay model or when the
#     zero dynamics N has wound a full turn, instead of winding up until Ts_max;
#   * after the first VCC cycle, loops in the joints planned on the model's holonomy: the body
#     angle error left by the first cycle is re-measured at the target and each loop removes all
#     of it but the model's error in the enclosed curvature (a fraction ~0.1 per loop).
# Why each value is what it is: docs/robustness.md ("A controller that survives a real plant").
scenario: space_robot_robust
description: "Two-arm space robot, paper start/target, VCC cycle + holonomy loops, robust to a +-10 % plant"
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
  lambda1: 10.0  # [1/s] as configs/space_robot_converged.yaml
  lambda2: 20.0  # [1/s] > lambda1 (P1)
  lambda3: 6.0   # [1/s]
schedule:
  kind: cycles
  H_tol: 2.0e-4    # [rad] stage 1 ends once |psi1 - psi1r| <= H_tol ...
  F_tol: 1.0e-5    # [rad] ... and |F - F0| <= F_tol
  Ts_max: 12.0     # [s] longest stage 1
  # anti-windup: with a plant 10 % off the model, F computed on the model is not invariant at
  # H = 0, so stage 1 may never converge while psi2 winds up at u_limit until Ts_max
  F_growth_max: 2.0         # stage 1 ends once |F - F0| / |H|^(lambda2/lambda1) has doubled
  N_excursion_max: 2*pi     # [rad] ... or once psi2 has turned a full turn from its start
  N_tol: 1.0e-6    # [rad] stage 2 ends once |psi2 - psi2r| <= N_tol (and |H| <= H_tol)
  theta_tol: 1.0e-4  # [rad] another loop while |theta - theta_r| > theta_tol (< tolerance.theta)
  max_cycles: 10   # the first VCC cycle and up to 9 loops
  # loops: psi1 out to psi1r +- loop_size with psi2 held, psi2 by the planned travel d at that
  # psi1 (stage 1 with a very fast lambda2, re-timed to u_limit), psi1 back, psi2 back (stage 2);
  # d makes the model's body angle end at theta_r. The planner takes the side whose psi2 leg
  # keeps stage 1's normalised P2 margin above 0.1 (100x the guard's threshold): at
  # psi1 = psi1r - 0.6 that holds for every psi2 (the P2 curves cross psi1 - psi1r > +0.7 rad).
  loop_size: 0.6        # [rad]
  loop_max_travel: 30.0 # [rad] longest psi2 travel of a loop
  # smaller loops for small errors e: |h| = min(loop_size, 10 sqrt(|e|)), 0.32 rad at 1e-3 rad,
  # 0.1 at 1e-4. A sampled plant ends the psi2 leg up to one control period late (0.05 rad of
  # psi2 at 100 Hz), and the error that leaves is proportional to |h|; not below ~sqrt(|e|),
  # or F = F0 on the plant holds psi2 before the planned travel
  loop_shrink: 10.0     # [rad / sqrt(rad)]
  departure: 0.05  # [rad] not used with loop_size (a start at H = 0 begins with stage 2)
  u_limit: 5.0     # [rad/s] joint-speed bound (uniform input scaling), below mujoco.u_max
simulation:
  T: 25.0        # [s] 200 plants 10 % off the model settle within 21 s (docs/robustness.md)
  rtol: 1.0e-10
  atol: 1.0e-12
  output_dt: 0.005
mujoco:
  timestep: 5.0e-5   # [s] RK4 (docs/physics.md); h kv / I_eff = 0.7 < 2.8 (RK4's limit)
  integrator: RK4
  control_rate: 1000 # [Hz]
  kv: 2000           # [N m s/rad] stiff servos, as configs/space_robot_converged.yaml
  u_max: 10          # [rad/s] actuator ctrlrange; the schedule keeps |u| <= u_limit = 5
  # the plain velocity servo this design was made and accepted with (docs/robustness.md),
  # written out so that a future default servo (docs/physics.md, "Servo fidelity") leaves it
  ki: 0              # [N m/rad or N/m] no integral part
  feedforward: none  # no computed-torque feed-forward
tolerance:
  theta: 1.0e-3      # [rad] converged: |theta - theta_r| within this ...
  joints: 1.0e-3     # [rad] ... and every joint within this at the end of the run
