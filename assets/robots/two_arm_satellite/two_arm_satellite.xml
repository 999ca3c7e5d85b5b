<!--
  Two-arm satellite: a spatial free-floating robot with four actuated joints. A cubic body
  floats on a free joint (attitude on SO(3)); on its +x and -x faces it carries an arm with a
  two-hinge shoulder: a yaw hinge about the body's z axis, then a pitch hinge about the yaw
  hub's y axis, then one long link. Every link is a capsule with its mass spread along its
  length, each arm ends in a tip sphere; the compiler computes every mass, centre of mass and
  inertia from the geoms (inertiafromgeom="true"). With zero angular momentum the body turns
  at omega = -I_lock(phi)^-1 Sigma(phi) phi_dot (vcc_mj.multibody.spatial derives both from
  MuJoCo). README.md has the parameter table.

  The joint ranges keep every link clear of the body and of the other arm (the shoulders sit
  0.05 m off the faces, |yaw| <= 1.4 rad keeps the links on their side, |pitch| <= 1.5 rad
  keeps them off the body's edge), so the robot needs no contacts (contype = conaffinity = 0);
  tests/test_spatial_robot.py checks it with contacts switched on. No gravity (scene.xml), no
  joint damping, armature or friction.
-->
<mujoco model="two_arm_satellite">
  <compiler angle="radian" inertiafromgeom="true" autolimits="true"/>

  <default>
    <default class="robot">
      <geom contype="0" conaffinity="0" group="1"/>
      <joint armature="0" damping="0" frictionloss="0" stiffness="0"/>
      <site group="3" size="0.01"/>
      <default class="yaw">
        <joint type="hinge" axis="0 0 1" range="-1.4 1.4"/>
      </default>
      <default class="pitch">
        <joint type="hinge" axis="0 1 0" range="-1.5 1.5"/>
      </default>
      <default class="servo">
        <!-- velocity servo: torque = kv (ctrl - q_dot) [N m s/rad]. kv 200: kv h / I_eff <= 0.70
             at RK4 5e-5 s over the joint box (I_eff, the softest mode of the joints'
             effective inertia, is 0.0143 kg m^2 with both arms pitched onto their yaw axes;
             measured unstable from kv 850, kv h / I_eff = 3.0: README.md "Servo stiffness") -->
        <velocity kv="200" ctrlrange="-4 4"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="body_mat" rgba="0.8 0.75 0.3 1"/>
    <material name="panel_mat" rgba="0.15 0.2 0.45 1"/>
    <material name="hub_mat" rgba="0.5 0.5 0.55 1"/>
    <material name="link1_mat" rgba="0.85 0.45 0.2 1"/>
    <material name="link2_mat" rgba="0.3 0.65 0.35 1"/>
    <material name="tip_mat" rgba="0.8 0.15 0.15 1"/>
  </asset>

  <worldbody>
    <body name="body" childclass="robot">
      <freejoint name="base"/>
      <!-- the body: a 0.4 m cube of 20 kg, a marker panel on +z to show its attitude -->
      <geom name="body_box" type="box" size="0.2 0.2 0.2" mass="20" material="body_mat"/>
      <geom name="panel" type="box" pos="0 0 0.2" size="0.12 0.12 0.005" mass="0" material="panel_mat"/>
      <site name="body_centre"/>
      <camera name="track" mode="trackcom" pos="2.2 -2.2 1.6" xyaxes="1 1 0 -0.35 0.35 0.87"/>
      <!-- arm 1 on the +x face: yaw hub (0.08 m capsule, 0.8 kg) about z, then a 0.66 m link
           of 4 kg about the hub's y axis, a 1.5 kg tip sphere at 0.7 m -->
      <body name="hub1" pos="0.25 0 0">
        <joint name="yaw1" class="yaw"/>
        <geom name="hub1_capsule" type="capsule" fromto="0 0 0 0.08 0 0" size="0.04" mass="0.8" material="hub_mat"/>
        <body name="link1" pos="0.08 0 0">
          <joint name="pitch1" class="pitch"/>
          <geom name="link1_capsule" type="capsule" fromto="0.04 0 0 0.7 0 0" size="0.035" mass="4" material="link1_mat"/>
          <geom name="tip1_sphere" type="sphere" pos="0.7 0 0" size="0.06" mass="1.5" material="tip_mat"/>
          <site name="tip1" pos="0.7 0 0"/>
        </body>
      </body>
      <!-- arm 2 on the -x face: the same arm, its frame turned by pi about z (it points along
           -x at yaw2 = pitch2 = 0) -->
      <body name="hub2" pos="-0.25 0 0" quat="0 0 0 1">
        <joint name="yaw2" class="yaw"/>
        <geom name="hub2_capsule" type="capsule" fromto="0 0 0 0.08 0 0" size="0.04" mass="0.8" material="hub_mat"/>
        <body name="link2" pos="0.08 0 0">
          <joint name="pitch2" class="pitch"/>
          <geom name="link2_capsule" type="capsule" fromto="0.04 0 0 0.7 0 0" size="0.035" mass="4" material="link2_mat"/>
          <geom name="tip2_sphere" type="sphere" pos="0.7 0 0" size="0.06" mass="1.5" material="tip_mat"/>
          <site name="tip2" pos="0.7 0 0"/>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <velocity name="yaw1_dot" class="servo" joint="yaw1"/>
    <velocity name="pitch1_dot" class="servo" joint="pitch1"/>
    <velocity name="yaw2_dot" class="servo" joint="yaw2"/>
    <velocity name="pitch2_dot" class="servo" joint="pitch2"/>
  </actuator>

  <sensor>
    <jointpos name="yaw1_pos" joint="yaw1"/>
    <jointpos name="pitch1_pos" joint="pitch1"/>
    <jointpos name="yaw2_pos" joint="yaw2"/>
    <jointpos name="pitch2_pos" joint="pitch2"/>
    <framequat name="attitude" objtype="body" objname="body"/>
    <!-- centre of mass and angular momentum about it, of the whole robot (the body's subtree) -->
    <subtreecom name="com" body="body"/>
    <subtreeangmom name="angmom" body="body"/>
  </sensor>
</mujoco>
