# The same 60 x 60 start grid as specs/space_roa.yaml on the reduced model (vectorised RK4).
base: space_robot
model: reduced
overrides:
  # the 60 starts with psi1 = target psi1 (a cell centre) have H(q0) = 0, where stage 1 is
  # singular: they start with the paper's departure motion (no effect on any other start)
  - schedule.depart=true
grid:
  initial.psi1: {linspace: [-pi + pi/60, pi - pi/60, 60]}
  initial.psi2: {linspace: [-pi + pi/60, pi - pi/60, 60]}
chunk_size: 400
