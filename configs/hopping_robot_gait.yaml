# The hopping robot with a foot hopping in MuJoCo (docs/hopping.md): contact-driven stance and
# flight, the flight planned with the angular momentum measured at lift-off, hop after hop.
# Twelve hops at a 4.2 m apex (the centre of mass 1 m above its touchdown height), the body
# landing upright, then at +90 deg, upright, -90 deg, ... (a 90 deg change at every
# touchdown), then four hops forward at 0.5 m/s. Each command is a number (every hop) or a
# list, one per hop (the last one repeats).
scenario: hopping_robot_gait
description: "Hopping robot with a foot: 16 hops in MuJoCo, 90 deg attitude changes, then forward"
system: hopping_robot_foot
params:
  M: 2.0        # body mass [kg]
  J: 0.6666666666666666  # body moment of inertia about its CG [kg m^2] (paper: 2/3)
  r: 1.0        # waist joint offset from the body CG [m]
  m1: 0.5       # point masses at the lower-leg tip and the foot [kg] (the foot 0.05)
  m2: 0.1       # point mass at the upper-leg centre [kg]
  d: 1.0        # half length of the upper leg [m]
gait:
  hops: 16
  apex_height: 4.2          # [m] centre of mass at the flight's apex
  forward_speed: [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0.5]   # [m/s]
  body_attitude: [0, pi/2, 0, -pi/2, 0, pi/2, 0, -pi/2, 0, pi/2, 0, -pi/2, 0]  # [rad] at touchdown
  ground: flat              # flat, or rough (steps of +-step_height [m] from seed)
  gravity: 9.81             # [m/s^2]
