<!--
  Open scene.xml, not this file: the physics settings (zero gravity, RK4, the timestep) are
  scene.xml's. This file alone has no <option>, so MuJoCo's defaults apply: Euler at 2 ms, at
  which the velocity servos make the simulation unstable within about 0.01 s of a non-zero
  command (MuJoCo warns "Nan, Inf or huge value in QACC" and resets), and gravity -9.81 m/s^2
  along z, normal to the plane of motion. View it with
  python -m mujoco.viewer --mjcf assets/robots/space_robot/scene.xml

  Two-arm space robot (paper Section 4, Fig. 4), planar in the x-y plane, rotations about +z.

  Values are the paper's (J = 1, M = 5, m1 = 3, m2 = 3.5, l1 = 0.3, l2 = 0.35, r = 0.18; README.md
  has the table), so scene.xml (which includes this
  file) opens as it is in the viewer. At load time the package replaces
  exactly the mass-carrying fields that these parameters set (vcc_mj.multibody.params.
  physical_fields: the masses, inertias, mass positions and joint offsets marked "param" below)
  with the YAML config's values, for a single model and for every run of a batch alike; everything
  else is this file's. The visual geoms carry no mass: their ends follow the bodies they depict
  and their sizes scale with the robot (vcc_mj.multibody.params.visual_fields).

  Geometry fixed by eq. (50) (derivation in docs/physics.md):
  - the hinges sit on opposite sides of the body CG, at (+r, 0, 0) and (-r, 0, 0): the m1 m2 4 r^2
    term of a is the squared distance 2r between them;
  - at psi = 0 each arm points straight away from the body CG, arm 1 along +x, arm 2 along -x:
    this gives the cos(psi1), cos(psi2) terms, and the + cos(psi1 - psi2) term;
  - psi1, psi2 are measured clockwise (hinge axis -z) while theta is counterclockwise (+z): with
    both senses equal the psi terms of the momentum would be +b, +c; eq. (50) has -b, -c.

  The floating base is two slides and a hinge (not a free joint): the exact planar coordinates,
  no constraint force, theta read straight from qpos.
-->
<mujoco model="space_robot">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>

  <default>
    <default class="robot">
      <!-- physics comes from the explicit <inertial> elements; geoms are for looking only -->
      <geom contype="0" conaffinity="0" group="1" mass="0"/>
      <!-- no armature, damping or friction -->
      <joint limited="false" armature="0" damping="0" frictionloss="0" stiffness="0"/>
      <site group="3" size="0.01"/>
      <default class="arm_hinge">
        <!-- arm angles are measured clockwise, opposite to theta (eq. 50) -->
        <joint type="hinge" axis="0 0 -1"/>
      </default>
      <default class="servo">
        <!-- velocity servo: torque = kv (ctrl - psi_dot) [N m s/rad]; ctrlrange = +-u_max -->
        <velocity kv="500" ctrlrange="-100 100"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="body_mat" rgba="0.25 0.45 0.75 1"/>
    <material name="arm1_mat" rgba="0.85 0.55 0.2 1"/>
    <material name="arm2_mat" rgba="0.3 0.7 0.35 1"/>
    <material name="mass_mat" rgba="0.8 0.15 0.15 1"/>
  </asset>

  <worldbody>
    <body name="base" childclass="robot">
      <joint name="base_x" type="slide" axis="1 0 0"/>
      <joint name="base_y" type="slide" axis="0 1 0"/>
      <joint name="theta" type="hinge" axis="0 0 1"/>
      <!-- param M [kg] = mass, J [kg m^2] = diaginertia (only the z entry matters in the plane) -->
      <inertial pos="0 0 0" mass="5" diaginertia="1 1 1"/>
      <geom name="base_box" type="box" size="0.18 0.108 0.027" material="body_mat"/>
      <site name="base_cg"/>
      <camera name="track" mode="trackcom" pos="0 0 2.275" xyaxes="1 0 0 0 1 0"/>
      <!-- arm 1: param r [m]: hinge at pos = (+r, 0, 0) on the body's x axis; the arm of length
           l1 points along +x at psi1 = 0 -->
      <body name="arm1" pos="0.18 0 0">
        <joint name="psi1" class="arm_hinge"/>
        <!-- param m1 [kg] = mass, l1 [m]: pos = (l1, 0, 0), at the tip; point_inertia =
             diaginertia (MuJoCo needs a positive one; the paper's is 0) -->
        <inertial pos="0.3 0 0" mass="3" diaginertia="1e-9 1e-9 1e-9"/>
        <geom name="arm1_capsule" type="capsule" fromto="0 0 0 0.3 0 0" size="0.01625" material="arm1_mat"/>
        <geom name="tip1_sphere" type="sphere" pos="0.3 0 0" size="0.039" material="mass_mat"/>
        <site name="shoulder1"/>
        <site name="tip1" pos="0.3 0 0"/>
      </body>
      <!-- arm 2: param r: hinge at pos = (-r, 0, 0), frame turned by pi so that its x axis (the
           arm) points along -x -->
      <body name="arm2" pos="-0.18 0 0" quat="0 0 0 1">
        <joint name="psi2" class="arm_hinge"/>
        <!-- param m2 [kg] = mass, l2 [m]: pos = (l2, 0, 0), at the tip; point_inertia =
             diaginertia -->
        <inertial pos="0.35 0 0" mass="3.5" diaginertia="1e-9 1e-9 1e-9"/>
        <geom name="arm2_capsule" type="capsule" fromto="0 0 0 0.35 0 0" size="0.01625" material="arm2_mat"/>
        <geom name="tip2_sphere" type="sphere" pos="0.35 0 0" size="0.039" material="mass_mat"/>
        <site name="shoulder2"/>
        <site name="tip2" pos="0.35 0 0"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <velocity name="psi1_dot" class="servo" joint="psi1"/>
    <velocity name="psi2_dot" class="servo" joint="psi2"/>
  </actuator>

  <sensor>
    <jointpos name="psi1_pos" joint="psi1"/>
    <jointpos name="psi2_pos" joint="psi2"/>
    <jointpos name="theta_pos" joint="theta"/>
    <jointvel name="psi1_vel" joint="psi1"/>
    <jointvel name="psi2_vel" joint="psi2"/>
    <jointvel name="theta_vel" joint="theta"/>
    <!-- centre of mass and angular momentum about it, of the whole robot (the base's subtree) -->
    <subtreecom name="com" body="base"/>
    <subtreeangmom name="angmom" body="base"/>
  </sensor>
</mujoco>
