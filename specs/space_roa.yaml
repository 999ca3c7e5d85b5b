# The space robot's region of attraction over the initial arm angles, on MuJoCo
# (docs/studies.md, "space robot region of attraction"): 60 x 60 cell centres of [-pi, pi)^2,
# the paper's theta(0), target, gains and schedule (Ts = 0.5 s, T = 4 s).
#
#   vcc-mj sweep space_roa --out sweeps/space_roa     (or the file: specs/space_roa.yaml)
#   vcc-mj study plot_roa sweeps/space_roa/results.csv
base: space_robot
model: mujoco
overrides:
  # docs/physics.md: the cheapest setting that keeps the momentum drift <= 1e-5 and theta
  # within 1e-4 rad of the 0.025 ms reference on a sample of this grid (the config keeps
  # 0.05 ms, pinned by the tests): RK4 at 1/15 ms, 15 steps per 1 ms control period
  - mujoco.timestep=1e-3/15
  # the 60 starts with psi1 = target psi1 (a cell centre) have H(q0) = 0, where stage 1 is
  # singular: they start with the paper's departure motion (no effect on any other start)
  - schedule.depart=true
grid:
  initial.psi1: {linspace: [-pi + pi/60, pi - pi/60, 60]}
  initial.psi2: {linspace: [-pi + pi/60, pi - pi/60, 60]}
# runs per task: the controller's per-instant cost is paid once per batch, so larger batches
# spend a smaller share of the time outside the physics (docs/performance.md): 1.9 % of the
# stepping's CPU time for 1800 runs, 3.7 % for 600 (scripts/bench_sweep_phases.py). Two
# chunks of 1800 keep both workers of a 2-core LocalCluster busy to the end: the grid dealt
# round robin gives each chunk every other start: their simulated seconds differ by 0.1 %
# on the reduced model of the same grid (6 chunks of 600 on 2 workers: 0.4 %). On W workers,
# ceil(3600 / W) keeps each of them busy.
chunk_size: 1800
