<!--
  Three-appendage satellite: the smallest spatial example, a cube on a free joint carrying three
  single-hinge appendages on non-parallel axes (one per face +x, +y, +z, each swinging in the
  plane of its face's normal and the next axis). Every appendage is a capsule with its mass
  spread along its length and a tip sphere; the compiler computes masses and inertias from the
  geoms. With zero angular momentum the body turns at omega = -I_lock(phi)^-1 Sigma(phi) phi_dot
  (vcc_mj.multibody.spatial); the three brackets of the joints span all three axes, so loops of
  three joints reach any attitude. README.md has the parameter table.

  The joint ranges keep every appendage clear of the body and of the others (each swings at
  least 0.05 m off its face, in its own plane), so there are no contacts. No gravity
  (scene.xml), no joint damping, armature or friction.
-->
<mujoco model="three_appendage_satellite">
  <compiler angle="radian" inertiafromgeom="true" autolimits="true"/>

  <default>
    <default class="robot">
      <geom contype="0" conaffinity="0" group="1"/>
      <joint type="hinge" range="-1.3 1.3" armature="0" damping="0" frictionloss="0" stiffness="0"/>
      <site group="3" size="0.01"/>
      <default class="servo">
        <!-- velocity servo: torque = kv (ctrl - q_dot) [N m s/rad] (README.md "Servo stiffness") -->
        <velocity kv="200" ctrlrange="-4 4"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="body_mat" rgba="0.75 0.75 0.78 1"/>
    <material name="a1_mat" rgba="0.85 0.45 0.2 1"/>
    <material name="a2_mat" rgba="0.3 0.65 0.35 1"/>
    <material name="a3_mat" rgba="0.3 0.45 0.85 1"/>
    <material name="tip_mat" rgba="0.8 0.15 0.15 1"/>
  </asset>

  <worldbody>
    <body name="body" childclass="robot">
      <freejoint name="base"/>
      <!-- the body: a 0.3 m cube of 10 kg -->
      <geom name="body_box" type="box" size="0.15 0.15 0.15" mass="10" material="body_mat"/>
      <site name="body_centre"/>
      <camera name="track" mode="trackcom" pos="1.8 -1.8 1.3" xyaxes="1 1 0 -0.35 0.35 0.87"/>
      <!-- appendage 1 on +x: hinge about z, a 0.5 m capsule of 2 kg along x, 0.8 kg tip -->
      <body name="app1" pos="0.2 0 0">
        <joint name="hinge1" axis="0 0 1"/>
        <geom name="app1_capsule" type="capsule" fromto="0.03 0 0 0.5 0 0" size="0.03" mass="2" material="a1_mat"/>
        <geom name="tip1_sphere" type="sphere" pos="0.5 0 0" size="0.05" mass="0.8" material="tip_mat"/>
      </body>
      <!-- appendage 2 on +y: hinge about x, along y -->
      <body name="app2" pos="0 0.2 0">
        <joint name="hinge2" axis="1 0 0"/>
        <geom name="app2_capsule" type="capsule" fromto="0 0.03 0 0 0.5 0" size="0.03" mass="2" material="a2_mat"/>
        <geom name="tip2_sphere" type="sphere" pos="0 0.5 0" size="0.05" mass="0.8" material="tip_mat"/>
      </body>
      <!-- appendage 3 on +z: hinge about y, along z -->
      <body name="app3" pos="0 0 0.2">
        <joint name="hinge3" axis="0 1 0"/>
        <geom name="app3_capsule" type="capsule" fromto="0 0 0.03 0 0 0.5" size="0.03" mass="2" material="a3_mat"/>
        <geom name="tip3_sphere" type="sphere" pos="0 0 0.5" size="0.05" mass="0.8" material="tip_mat"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <velocity name="hinge1_dot" class="servo" joint="hinge1"/>
    <velocity name="hinge2_dot" class="servo" joint="hinge2"/>
    <velocity name="hinge3_dot" class="servo" joint="hinge3"/>
  </actuator>

  <sensor>
    <framequat name="attitude" objtype="body" objname="body"/>
    <subtreecom name="com" body="body"/>
    <subtreeangmom name="angmom" body="body"/>
  </sensor>
</mujoco>
