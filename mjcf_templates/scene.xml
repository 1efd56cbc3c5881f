<!--
  modevo scene shell. The MJCF writer (src/mjcf/) copies this file, overwrites the
  attributes that come from the [physics] config section (option, the geom/joint/motor
  defaults), and inserts the robot into <worldbody>, <actuator> and <sensor>.
  The values below are the paper's (Akrour & Djedi 2019, §2.2), so the file also loads as is.
  Stay inside the attribute subset that both MuJoCo 2.2 and current MuJoCo accept.
  [physics] friction_model = "stick" adds cone="elliptic" noslip_iterations="10" to <option>
  and solreffriction="2*timestep 1" to the joint default (docs/decisions.md); the default
  "soft" adds nothing. [physics] contacts = "stiff" adds solref="4*timestep 1" to the geom
  default (every module and the floor); the default "soft" adds nothing.
-->
<mujoco model="modevo">
  <compiler angle="radian" inertiafromgeom="true"/>
  <option timestep="0.002" gravity="0 0 -9.81" integrator="Euler">
    <!-- interpenetration of neighbours is forbidden: parent and child bodies collide -->
    <flag filterparent="disable"/>
  </option>
  <visual>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.6 0.6 0.6" specular="0.1 0.1 0.1"/>
    <quality shadowsize="2048"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.82 0.84 0.86" rgb2="0.70 0.72 0.75" width="256" height="256"/>
    <material name="floor" texture="grid" texrepeat="40 40" reflectance="0.05"/>
    <material name="module" rgba="0.25 0.50 0.85 1"/>
    <material name="root" rgba="0.55 0.55 0.58 1"/>
  </asset>
  <default>
    <geom type="box" density="1000" friction="0.5 0.005 0.0001" condim="3" material="module"/>
    <joint type="hinge" limited="true" damping="0.02" frictionloss="0.2" armature="0"/>
    <motor ctrllimited="true" ctrlrange="-1.75 1.75" gear="1"/>
  </default>
  <worldbody>
    <light name="sun" directional="true" pos="0 0 5" dir="-0.3 -0.3 -1" diffuse="0.6 0.6 0.6" castshadow="true"/>
    <geom name="floor" type="plane" size="50 50 0.1" material="floor" friction="0.5 0.005 0.0001"/>
  </worldbody>
  <actuator>
  </actuator>
  <sensor>
  </sensor>
</mujoco>
