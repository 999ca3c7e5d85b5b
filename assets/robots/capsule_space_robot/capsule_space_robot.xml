<!--
  Capsule-arm space robot: a planar free-floating robot beyond the paper's two, for system: mjcf.

  Nothing here is a point mass. The body is a box with an off-centre payload box, each arm is a
  capsule with its mass spread along its length and a spherical gripper at its end; the compiler
  computes every mass, centre of mass and inertia from the geoms (inertiafromgeom="true"). The
  two shoulder hinges sit off the body's centre of mass and off its axes of symmetry, at
  different heights, and the arms differ in length and mass: the momentum map a, b, c of this
  robot has no closed form the paper's eqs. (34)/(50) would give, and the package derives it from
  MuJoCo (vcc_mj.multibody.reduce). README.md has the parameter table.

  Planar in the x-y plane: the floating base is two slides and a hinge (no free joint), the
  shoulders are hinges about +z, like theta. No gravity here (scene.xml sets it to zero), no
  contacts (contype = conaffinity = 0), no joint damping, armature or friction.
-->
<mujoco model="capsule_space_robot">
  <compiler angle="radian" inertiafromgeom="true" autolimits="true"/>

  <default>
    <default class="robot">
      <geom contype="0" conaffinity="0" group="1"/>
      <joint limited="false" armature="0" damping="0" frictionloss="0" stiffness="0"/>
      <site group="3" size="0.01"/>
      <default class="shoulder">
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
    <material name="payload_mat" rgba="0.35 0.35 0.45 1"/>
    <material name="arm1_mat" rgba="0.85 0.55 0.2 1"/>
    <material name="arm2_mat" rgba="0.3 0.7 0.35 1"/>
    <material name="grip_mat" rgba="0.8 0.15 0.15 1"/>
  </asset>

  <worldbody>
    <body name="body" childclass="robot">
      <joint name="base_x" type="slide" axis="1 0 0"/>
      <joint name="base_y" type="slide" axis="0 1 0"/>
      <joint name="yaw" type="hinge" axis="0 0 1"/>
      <!-- the body: a 0.5 m x 0.3 m box of 6 kg, and a 2 kg payload box off its centre -->
      <geom name="body_box" type="box" size="0.25 0.15 0.04" mass="6" material="body_mat"/>
      <geom name="payload" type="box" pos="-0.08 0.09 0" size="0.07 0.05 0.04" mass="2" material="payload_mat"/>
      <site name="body_centre"/>
      <camera name="track" mode="trackcom" pos="0 0 3" xyaxes="1 0 0 0 1 0"/>
      <!-- arm 1: shoulder at the right edge, above the body's axis; a 0.45 m capsule of 1.5 kg
           pointing along +x at shoulder1 = 0, a 0.8 kg gripper sphere at its end -->
      <body name="arm1" pos="0.25 0.06 0">
        <joint name="shoulder1" class="shoulder"/>
        <geom name="arm1_capsule" type="capsule" fromto="0.03 0 0 0.45 0 0" size="0.03" mass="1.5" material="arm1_mat"/>
        <geom name="grip1" type="sphere" pos="0.45 0 0" size="0.05" mass="0.8" material="grip_mat"/>
        <site name="tip1" pos="0.45 0 0"/>
      </body>
      <!-- arm 2: shoulder at the left edge, below the axis; a 0.35 m capsule of 2 kg pointing
           along -x at shoulder2 = 0 (frame turned by pi), a 1.2 kg gripper sphere -->
      <body name="arm2" pos="-0.25 -0.08 0" quat="0 0 0 1">
        <joint name="shoulder2" class="shoulder"/>
        <geom name="arm2_capsule" type="capsule" fromto="0.035 0 0 0.35 0 0" size="0.035" mass="2" material="arm2_mat"/>
        <geom name="grip2" type="sphere" pos="0.35 0 0" size="0.06" mass="1.2" material="grip_mat"/>
        <site name="tip2" pos="0.35 0 0"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <velocity name="shoulder1_dot" class="servo" joint="shoulder1"/>
    <velocity name="shoulder2_dot" class="servo" joint="shoulder2"/>
  </actuator>

  <sensor>
    <jointpos name="shoulder1_pos" joint="shoulder1"/>
    <jointpos name="shoulder2_pos" joint="shoulder2"/>
    <jointpos name="yaw_pos" joint="yaw"/>
    <!-- centre of mass and angular momentum about it, of the whole robot (the body's subtree) -->
    <subtreecom name="com" body="body"/>
    <subtreeangmom name="angmom" body="body"/>
  </sensor>
</mujoco>
