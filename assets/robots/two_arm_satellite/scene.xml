<!-- Scene for the two_arm_satellite: options, light, backdrop. Open with
     python -m mujoco.viewer --mjcf assets/robots/two_arm_satellite/scene.xml -->
<mujoco model="two_arm_satellite_scene">
  <include file="two_arm_satellite.xml"/>

  <!-- In orbit: zero gravity. RK4 at 0.05 ms as for the planar robots (docs/physics.md). -->
  <option timestep="5e-05" integrator="RK4" gravity="0 0 0"/>

  <statistic center="0 0 0" extent="2"/>

  <visual>
    <headlight ambient="0.3 0.3 0.3" diffuse="0.4 0.4 0.4" specular="0.1 0.1 0.1"/>
    <global offwidth="1280" offheight="960"/>
  </visual>

  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.75 0.75 0.75" rgb2="0.65 0.65 0.65" width="512" height="512"/>
    <material name="grid_mat" texture="grid" texrepeat="1 1" texuniform="true"/>
  </asset>

  <worldbody>
    <light name="top" pos="0 0 20" dir="0 0 -1" directional="true"/>
    <geom name="backdrop" type="plane" pos="0 0 -1.5" size="0 0 0.05" material="grid_mat" contype="0" conaffinity="0"/>
    <camera name="side" pos="3.5 -3.5 2.0" xyaxes="1 1 0 -0.3 0.3 0.9"/>
  </worldbody>
</mujoco>
