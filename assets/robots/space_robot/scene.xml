<!-- Scene for the space_robot: options, light, backdrop. Open with
     python -m mujoco.viewer --mjcf assets/robots/space_robot/scene.xml -->
<mujoco model="space_robot_scene">
  <include file="space_robot.xml"/>

  <!-- In flight / in orbit: zero gravity, so the only way to turn the body is through the joints
       and the conservation of angular momentum. RK4 at 0.05 ms: chosen by measurement
       (docs/physics.md); the package sets both from the config's mujoco section at load time. -->
  <option timestep="5e-05" integrator="RK4" gravity="0 0 0"/>

  <statistic center="0 0 0" extent="1"/>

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
    <!-- backdrop below the plane of motion, for looking only (no contacts) -->
    <geom name="backdrop" type="plane" pos="0 0 -0.2" size="0 0 0.05" material="grid_mat" contype="0" conaffinity="0"/>
    <camera name="top" pos="0 0 3" xyaxes="1 0 0 0 1 0"/>
  </worldbody>
</mujoco>
