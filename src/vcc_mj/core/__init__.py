"""The pure core: reduced systems, the VCC law, schedules and first integrals.

Everything here is a function of typed values (floats, arrays, frozen dataclasses). Nothing in
this package imports the config module, MuJoCo or any simulator: the config is read once at the
edge (:mod:`vcc_mj.scenario`) and the simulators (:mod:`vcc_mj.sim`) drive the core.
"""
