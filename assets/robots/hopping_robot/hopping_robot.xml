<!--
  Open scene.xml, not this file: the physics settings (zero gravity, RK4, the timestep) are
  scene.xml's. This file alone has no <option>, so MuJoCo's defaults apply: Euler at 2 ms, at
  which the velocity servos make the simulation unstable within about 0.01 s of a non-zero
  command (MuJoCo warns "Nan, Inf or huge value in QACC" and resets), and gravity -9.81 m/s^2
  along z, normal to the plane of motion. View it with
  python -m mujoco.viewer --mjcf assets/robots/hopping_robot/scene.xml

  Hopping robot in flight (paper Section 3, Fig. 2), planar in the x-y plane, rotations about +z.

  Values are the paper's (M = 2, J = 2/3, r = 1, m1 = 0.5, m2 = 0.1, d = 1; README.md has the
  table), so scene.xml (which includes this
  file) opens as it is in the viewer. At load time the package replaces exactly the
  mass-carrying fields that these parameters set (vcc_mj.multibody.params.physical_fields: the
  masses, inertias, mass positions and joint offsets marked "param" below) with the YAML config's
  values, for a single model and for every run of a batch alike; everything else is this file's.
  The visual geoms carry no mass: their ends follow the bodies they depict and their sizes scale
  with the robot (vcc_mj.multibody.params.visual_fields).

  Layout (base frame): the body's CG is the base origin; the waist hinge psi sits at (0, -r, 0), so
  at theta = 0 the leg hangs along -y. The upper leg (length 2d, point mass m2 at its centre) and
  the prismatic lower leg (point mass m1 at its tip, 2d + l from the waist) are collinear, and at
  psi = 0 they point straight away from the body CG (the 2 c2 cos(psi) term of eq. 34 needs the
  waist offset and the leg on one line at psi = 0). psi is counterclockwise, like theta, which
  gives b = +m1 M r sin(psi) in eq. (34).

  The floating base is two slides and a hinge (not a free joint): these are the robot's exact
  planar coordinates, so no constraint force is needed to hold the motion in the plane, theta is a
  joint coordinate read straight from qpos, and the generalised momentum of the theta hinge is the
  angular momentum that MuJoCo must conserve.
-->
<mujoco model="hopping_robot">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>

  <default>
    <default class="robot">
      <!-- physics comes from the explicit <inertial> elements; geoms are for looking only -->
      <geom contype="0" conaffinity="0" group="1" mass="0"/>
      <!-- no armature, damping or friction: they would add to the dynamics what the paper's
           model does not have -->
      <joint limited="false" armature="0" damping="0" frictionloss="0" stiffness="0"/>
      <site group="3" size="0.02"/>
      <default class="servo">
        <!-- velocity servo: force = kv (ctrl - qdot) [N s/m, N m s/rad]; ctrlrange = +-u_max -->
        <velocity kv="1000" ctrlrange="-50 50"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="body_mat" rgba="0.25 0.45 0.75 1"/>
    <material name="leg_mat" rgba="0.85 0.55 0.2 1"/>
    <material name="lower_leg_mat" rgba="0.6 0.6 0.6 1"/>
    <material name="mass_mat" rgba="0.8 0.15 0.15 1"/>
  </asset>

  <worldbody>
    <body name="base" childclass="robot">
      <joint name="base_x" type="slide" axis="1 0 0"/>
      <joint name="base_y" type="slide" axis="0 1 0"/>
      <joint name="theta" type="hinge" axis="0 0 1"/>
      <!-- param M [kg] = mass, J [kg m^2] = diaginertia (only the z entry matters in the plane) -->
      <inertial pos="0 0 0" mass="2" diaginertia="0.6666666666666666 0.6666666666666666 0.6666666666666666"/>
      <geom name="base_box" type="box" size="0.6 1 0.15" material="body_mat"/>
      <site name="base_cg"/>
      <camera name="track" mode="trackcom" pos="0 0 8" xyaxes="1 0 0 0 1 0"/>
      <!-- param r [m]: the waist at pos = (0, -r, 0) from the body CG; the leg frame's x axis is
           the leg axis -->
      <body name="upper_leg" pos="0 -1 0" quat="0.7071067811865476 0 0 -0.7071067811865476">
        <joint name="psi" type="hinge" axis="0 0 1"/>
        <!-- param m2 [kg] = mass, d [m]: pos = (d, 0, 0), the centre of the upper leg (length 2d);
             point_inertia = diaginertia (MuJoCo needs a positive one; the paper's is 0) -->
        <inertial pos="1 0 0" mass="0.1" diaginertia="1e-9 1e-9 1e-9"/>
        <geom name="upper_leg_capsule" type="capsule" fromto="0 0 0 2 0 0" size="0.06" material="leg_mat"/>
        <geom name="m2_sphere" type="sphere" pos="1 0 0" size="0.1" material="mass_mat"/>
        <site name="waist"/>
        <!-- param d: pos = (2d, 0, 0); the lower leg slides out of the upper leg's end, its tip
             is 2d + l from the waist -->
        <body name="lower_leg" pos="2 0 0">
          <joint name="l" type="slide" axis="1 0 0"/>
          <!-- param m1 [kg] = mass at the tip; point_inertia = diaginertia -->
          <inertial pos="0 0 0" mass="0.5" diaginertia="1e-9 1e-9 1e-9"/>
          <geom name="lower_leg_capsule" type="capsule" fromto="-2 0 0 0 0 0" size="0.035" material="lower_leg_mat"/>
          <geom name="foot_sphere" type="sphere" size="0.15" material="mass_mat"/>
          <site name="foot"/>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <velocity name="l_dot" class="servo" joint="l"/>
    <velocity name="psi_dot" class="servo" joint="psi"/>
  </actuator>

  <sensor>
    <jointpos name="l_pos" joint="l"/>
    <jointpos name="psi_pos" joint="psi"/>
    <jointpos name="theta_pos" joint="theta"/>
    <jointvel name="l_vel" joint="l"/>
    <jointvel name="psi_vel" joint="psi"/>
    <jointvel name="theta_vel" joint="theta"/>
    <!-- centre of mass and angular momentum about it, of the whole robot (the base's subtree) -->
    <subtreecom name="com" body="base"/>
    <subtreeangmom name="angmom" body="base"/>
  </sensor>
</mujoco>
