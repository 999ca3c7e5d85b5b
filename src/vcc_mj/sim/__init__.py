"""The closed loop: one supervisor, plants behind one interface, one loop for 1..N runs.

:mod:`~vcc_mj.sim.supervisor` supervises B runs (schedules, guards, statuses), whatever steps
them; :mod:`~vcc_mj.sim.plants` holds what steps them (the reduced model's batch RK4 and DOP853
reference integrator, MuJoCo on MjData or ``mujoco.batch``); :mod:`~vcc_mj.sim.loop` closes the
loop. A single run is a batch of one through the same code.
"""
