<!-- The hopper on flat ground: gravity along -y (the vertical of the plane of motion), the
     ground the plane y = 0. Open with python -m mujoco.viewer --mjcf assets/robots/hopping_robot_foot/scene.xml -->
<mujoco model="hopping_robot_foot_scene">
  <include file="hopping_robot_foot.xml"/>

  <!-- RK4 at 0.025 ms: the flights' angular momentum stays constant to ~3e-7 of itself while
       the servos swing the leg at 20 rad/s (at 0.05 ms: 3e-6); the stance's stiff spring and
       contact are resolved at this step too -->
  <option timestep="2.5e-05" integrator="RK4" gravity="0 -9.81 0"/>

  <statistic center="0 2 0" extent="6"/>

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
    <geom name="backdrop" type="plane" pos="0 0 -0.5" size="0 0 0.05" material="grid_mat" contype="0" conaffinity="0"/>
    <!-- the ground: plane y = 0, normal +y; collides with the foot (1) and with the body and
         legs (2: a fall) -->
    <geom name="ground" type="plane" zaxis="0 1 0" size="0 0 0.05" rgba="0.3 0.5 0.3 1"
          contype="0" conaffinity="3" friction="1 0.005 0.0001" condim="3"/>
    <camera name="side" pos="0 2 14" xyaxes="1 0 0 0 1 0"/>
  </worldbody>
</mujoco>
