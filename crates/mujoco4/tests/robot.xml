<!-- Two modules as crates/model/src/mjcf writes them (a root box with a free joint and a
     hinged child with a motor, the writer's sensor names), on the scene template's floor
     and defaults (mjcf_templates/scene.xml). -->
<mujoco model="robot">
  <compiler angle="radian" inertiafromgeom="true"/>
  <option timestep="0.002" gravity="0 0 -9.81" integrator="Euler">
    <flag filterparent="disable"/>
  </option>
  <default>
    <geom type="box" density="1000" friction="0.5 0.005 0.0001" condim="3"/>
    <joint type="hinge" limited="true" damping="0.02" frictionloss="0.2" armature="0"/>
    <motor ctrllimited="true" ctrlrange="-1.75 1.75" gear="1"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="50 50 0.1" friction="0.5 0.005 0.0001"/>
    <body name="m0" pos="0 0 0.3">
      <freejoint name="root"/>
      <geom name="m0_box" type="box" size="0.04 0.04 0.04" density="1000"/>
      <site name="m0_site" size="0.005"/>
      <site name="m0_zone" type="box" size="0.042 0.042 0.042" rgba="0 0 0 0"/>
      <body name="m1" pos="0.085 0 0">
        <joint name="m1_hinge" type="hinge" pos="-0.0425 0 0" axis="0 1 0" limited="true" range="-1.5707963 1.5707963"/>
        <geom name="m1_box" type="box" size="0.04 0.04 0.04" density="1000"/>
        <site name="m1_site" size="0.005"/>
        <site name="m1_zone" type="box" size="0.042 0.042 0.042" rgba="0 0 0 0"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="m1_motor" joint="m1_hinge"/>
  </actuator>
  <sensor>
    <jointpos name="m1_jpos" joint="m1_hinge"/>
    <jointvel name="m1_jvel" joint="m1_hinge"/>
    <actuatorfrc name="m1_jtrq" actuator="m1_motor"/>
    <framequat name="m0_quat" objtype="body" objname="m0"/>
    <velocimeter name="m0_vel" site="m0_site"/>
    <gyro name="m0_gyro" site="m0_site"/>
    <touch name="m0_touch" site="m0_zone"/>
    <framequat name="m1_quat" objtype="body" objname="m1"/>
    <velocimeter name="m1_vel" site="m1_site"/>
    <gyro name="m1_gyro" site="m1_site"/>
    <touch name="m1_touch" site="m1_zone"/>
  </sensor>
</mujoco>
