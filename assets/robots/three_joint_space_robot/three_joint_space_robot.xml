<!--
  Three-joint space robot: a planar free-floating robot with three actuated joints, for
  system: mjcf with schedule.kind: global.

  A box body carries a two-link arm (shoulder1, elbow1) on its right edge and a one-link arm
  (shoulder2) on its left edge. Every link is a capsule with its mass spread along its length,
  and each arm ends in a gripper sphere; the compiler computes every mass, centre of mass and
  inertia from the geoms (inertiafromgeom="true"). The package derives the momentum map
  L = a theta_dot + b1 shoulder1_dot + b2 elbow1_dot + b3 shoulder2_dot from MuJoCo
  (vcc_mj.multibody.reduce). README.md has the parameter table.

  Planar in the x-y plane: the floating base is two slides and a hinge (no free joint), the
  arm joints are hinges about +z, like theta. No gravity here (scene.xml sets it to zero), no
  contacts (contype = conaffinity = 0), no joint damping, armature or friction.
-->
<mujoco model="three_joint_space_robot">
  <compiler angle="radian" inertiafromgeom="true" autolimits="true"/>

  <default>
    <default class="robot">
      <geom contype="0" conaffinity="0" group="1"/>
      <joint limited="false" armature="0" damping="0" frictionloss="0" stiffness="0"/>
      <site group="3" size="0.01"/>
      <default class="arm_joint">
        <joint type="hinge" axis="0 0 1"/>
      </default>
      <default class="servo">
        <!-- velocity servo: torque = kv (ctrl - q_dot) [N m s/rad]; the package sets kv and the
             ctrlrange from the config's mujoco: section -->
        <velocity kv="500" ctrlrange="-10 10"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="body_mat" rgba="0.25 0.45 0.75 1"/>
    <material name="upper_mat" rgba="0.85 0.55 0.2 1"/>
    <material name="fore_mat" rgba="0.9 0.75 0.3 1"/>
    <material name="arm2_mat" rgba="0.3 0.7 0.35 1"/>
    <material name="grip_mat" rgba="0.8 0.15 0.15 1"/>
  </asset>

  <worldbody>
    <body name="body" childclass="robot">
      <joint name="base_x" type="slide" axis="1 0 0"/>
      <joint name="base_y" type="slide" axis="0 1 0"/>
      <joint name="yaw" type="hinge" axis="0 0 1"/>
      <!-- the body: a 0.5 m x 0.3 m box of 7 kg -->
      <geom name="body_box" type="box" size="0.25 0.15 0.04" mass="7" material="body_mat"/>
      <site name="body_centre"/>
      <camera name="track" mode="trackcom" pos="0 0 3.5" xyaxes="1 0 0 0 1 0"/>
      <!-- arm 1, two links: shoulder1 at the right edge, above the body's axis; an upper arm
           of 0.35 m and 1.5 kg along +x at shoulder1 = 0, then elbow1 and a forearm of 0.3 m
           and 1 kg with a 0.6 kg gripper sphere at its end -->
      <body name="upper1" pos="0.25 0.05 0">
        <joint name="shoulder1" class="arm_joint"/>
        <geom name="upper1_capsule" type="capsule" fromto="0.03 0 0 0.35 0 0" size="0.03" mass="1.5" material="upper_mat"/>
        <body name="fore1" pos="0.35 0 0">
          <joint name="elbow1" class="arm_joint"/>
          <geom name="fore1_capsule" type="capsule" fromto="0.03 0 0 0.3 0 0" size="0.025" mass="1" material="fore_mat"/>
          <geom name="grip1" type="sphere" pos="0.3 0 0" size="0.045" mass="0.6" material="grip_mat"/>
          <site name="tip1" pos="0.3 0 0"/>
        </body>
      </body>
      <!-- arm 2, one link: shoulder2 at the left edge, below the axis; a 0.4 m capsule of 2 kg
           pointing along -x at shoulder2 = 0 (frame turned by pi), a 1 kg gripper sphere -->
      <body name="arm2" pos="-0.25 -0.06 0" quat="0 0 0 1">
        <joint name="shoulder2" class="arm_joint"/>
        <geom name="arm2_capsule" type="capsule" fromto="0.035 0 0 0.4 0 0" size="0.035" mass="2" material="arm2_mat"/>
        <geom name="grip2" type="sphere" pos="0.4 0 0" size="0.055" mass="1" material="grip_mat"/>
        <site name="tip2" pos="0.4 0 0"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <velocity name="shoulder1_dot" class="servo" joint="shoulder1"/>
    <velocity name="elbow1_dot" class="servo" joint="elbow1"/>
    <velocity name="shoulder2_dot" class="servo" joint="shoulder2"/>
  </actuator>

  <sensor>
    <jointpos name="shoulder1_pos" joint="shoulder1"/>
    <jointpos name="elbow1_pos" joint="elbow1"/>
    <jointpos name="shoulder2_pos" joint="shoulder2"/>
    <jointpos name="yaw_pos" joint="yaw"/>
    <!-- centre of mass and angular momentum about it, of the whole robot (the body's subtree) -->
    <subtreecom name="com" body="body"/>
    <subtreeangmom name="angmom" body="body"/>
  </sensor>
</mujoco>
