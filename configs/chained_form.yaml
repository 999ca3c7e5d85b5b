# Chained form of Section 2.3, Fig. 1: q(0) = 0, q_r = (2, 2, 2), lambda = (3, 5, 5), Ts = 2 s.
scenario: chained_form
description: "3-state chained form (eqs. 20-32), paper Fig. 1"
system: chained_form
params: {}
initial: {q1: 0.0, q2: 0.0, q3: 0.0}
target: {q1: 2.0, q2: 2.0, q3: 2.0}
gains:
  lambda1: 3.0   # [1/s] decay of H (eq. 8)
  lambda2: 5.0   # [1/s] decay of F - F0 in stage 1; > lambda1 (P1, eq. 29)
  lambda3: 5.0   # [1/s] decay of N - N0 in stage 2 (eq. 10)
schedule:
  kind: fixed
  Ts: 2.0        # [s] switch from stage 1 to stage 2
simulation:
  T: 5.0         # [s] length of the run (the paper's plot ends at 5 s)
  rtol: 1.0e-10  # DOP853 tolerances: halving them changes no reported digit (tests)
  atol: 1.0e-12
  output_dt: 0.005  # [s] sampling of trajectory.csv
