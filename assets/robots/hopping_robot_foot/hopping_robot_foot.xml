<!--
  The hopping robot with a foot (vcc_mj.robots.hopper; README.md has the parameter table).

  The paper's hopping robot (assets/robots/hopping_robot/: Section 3, Fig. 2) with the same body
  (M, J), waist hinge psi at (0, -r, 0), upper leg (m2 at d, length 2d) and prismatic lower leg l,
  plus what a robot needs to hop on the ground:
  - a foot body at the lower leg's tip, on a slide "spring" along the leg: a linear spring
    (stiffness k, a small damping) held at full extension s = 0 by a joint stop, with a preload
    (springref > 0) so that the foot is rigid in flight; s < 0 is compression;
  - the paper's m1 split between the lower leg's tip (m1 - m_foot) and the foot (m_foot): at
    s = 0 both sit at the tip, so in flight the robot is the paper's robot (eq. 34) exactly;
  - a foot sphere that collides (friction 1), and body and leg geoms that collide only with the
    ground (touching it is a fall);
  - the l servo is the thrust actuator: lengthening l in stance compresses the spring further
    (a series-elastic leg, as Raibert's air spring whose rest length the actuator sets).

  The floating base is two slides and a hinge (planar in x-y, rotations about +z); gravity acts
  along -y (scene.xml), the ground is the plane y = 0.
-->
<mujoco model="hopping_robot_foot">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>

  <default>
    <default class="robot">
      <!-- physics from the explicit <inertial> elements; the geoms of the body and legs collide
           only with the ground (contype 2 -> ground conaffinity 2): touching it is a fall -->
      <geom contype="2" conaffinity="0" group="1" mass="0"/>
      <joint limited="false" armature="0" damping="0" frictionloss="0" stiffness="0"/>
      <site group="3" size="0.02"/>
      <default class="servo">
        <velocity kv="3000" ctrlrange="-50 50"/>
      </default>
      <default class="visual">
        <geom contype="0" conaffinity="0"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="body_mat" rgba="0.25 0.45 0.75 1"/>
    <material name="leg_mat" rgba="0.85 0.55 0.2 1"/>
    <material name="lower_leg_mat" rgba="0.6 0.6 0.6 1"/>
    <material name="mass_mat" rgba="0.8 0.15 0.15 1"/>
    <material name="foot_mat" rgba="0.15 0.15 0.15 1"/>
  </asset>

  <worldbody>
    <body name="base" childclass="robot" pos="0 3.1 0">
      <joint name="base_x" type="slide" axis="1 0 0"/>
      <joint name="base_y" type="slide" axis="0 1 0"/>
      <joint name="theta" type="hinge" axis="0 0 1"/>
      <!-- param M [kg] = mass, J [kg m^2] = diaginertia -->
      <inertial pos="0 0 0" mass="2" diaginertia="0.6666666666666666 0.6666666666666666 0.6666666666666666"/>
      <geom name="base_box" type="box" size="0.6 1 0.15" material="body_mat"/>
      <site name="base_cg"/>
      <camera name="track" mode="trackcom" pos="0 0 12" xyaxes="1 0 0 0 1 0"/>
      <!-- param r [m]: the waist at (0, -r, 0); the leg frame's x axis is the leg axis -->
      <body name="upper_leg" pos="0 -1 0" quat="0.7071067811865476 0 0 -0.7071067811865476">
        <joint name="psi" type="hinge" axis="0 0 1"/>
        <!-- param m2 [kg] = mass at (d, 0, 0), d [m] -->
        <inertial pos="1 0 0" mass="0.1" diaginertia="1e-9 1e-9 1e-9"/>
        <geom name="upper_leg_capsule" type="capsule" fromto="0 0 0 2 0 0" size="0.06" material="leg_mat"/>
        <geom name="m2_sphere" class="visual" type="sphere" pos="1 0 0" size="0.1" material="mass_mat"/>
        <site name="waist"/>
        <!-- param d: pos = (2d, 0, 0); l slides out of the upper leg's end -->
        <body name="lower_leg" pos="2 0 0">
          <joint name="l" type="slide" axis="1 0 0" range="0 1.5" limited="true" solreflimit="0.002 1"/>
          <!-- m1 - m_foot [kg] at the tip -->
          <inertial pos="0 0 0" mass="0.45" diaginertia="1e-9 1e-9 1e-9"/>
          <geom name="lower_leg_capsule" class="visual" type="capsule" fromto="-2 0 0 0 0 0" size="0.035" material="lower_leg_mat"/>
          <!-- the spring: s in [-s_max, 0], stop at 0 (full extension), rest at springref > 0
               (the preload k springref presses the foot on its stop in flight) -->
          <body name="foot">
            <joint name="spring" type="slide" axis="1 0 0" range="-0.5 0" limited="true"
                   stiffness="1200" springref="0.02" damping="1" solreflimit="0.002 1"/>
            <!-- m_foot [kg] -->
            <inertial pos="0 0 0" mass="0.05" diaginertia="1e-9 1e-9 1e-9"/>
            <geom name="foot" type="sphere" size="0.05" contype="1" conaffinity="0" solref="0.002 1"
                  friction="1 0.005 0.0001" condim="3" material="foot_mat"/>
            <site name="foot"/>
          </body>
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
    <jointpos name="spring_pos" joint="spring"/>
    <jointvel name="l_vel" joint="l"/>
    <jointvel name="psi_vel" joint="psi"/>
    <jointvel name="theta_vel" joint="theta"/>
    <jointvel name="spring_vel" joint="spring"/>
    <subtreecom name="com" body="base"/>
    <subtreeangmom name="angmom" body="base"/>
    <subtreelinvel name="com_vel" body="base"/>
  </sensor>
</mujoco>
