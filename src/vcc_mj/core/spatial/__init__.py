"""Spatial free-floating robots: attitude on SO(3), the mechanical connection, the planner.

Pure numpy: the connection's coefficients come in as plain arrays
(:mod:`vcc_mj.multibody.spatial` fits them to MuJoCo).
"""
