<?xml version="1.0"?>
<!-- A heavy sculpture for the dam-break scenes: a torus standing on a plinth. The torus
     mesh is fluidrig's own (urdf/meshes/torus.obj, generated). Granite, 2700 kg/m^3. -->
<robot name="sculpture">
  <link name="plinth">
    <inertial>
      <origin xyz="0 0 0.025"/>
      <mass value="8.1"/>
      <inertia ixx="0.0371" ixy="0" ixz="0" iyy="0.0371" iyz="0" izz="0.0608"/>
    </inertial>
    <collision name="plinth_box">
      <origin xyz="0 0 0.025"/>
      <geometry><box size="0.3 0.2 0.05"/></geometry>
    </collision>
  </link>
  <link name="torus">
    <inertial>
      <mass value="8.53"/>
      <inertia ixx="0.0496" ixy="0" ixz="0" iyy="0.0496" iyz="0" izz="0.0921"/>
    </inertial>
    <collision name="torus_mesh">
      <origin rpy="1.5707963 0 0"/>
      <geometry><mesh filename="meshes/torus.obj"/></geometry>
    </collision>
  </link>
  <joint name="plinth_to_torus" type="fixed">
    <parent link="plinth"/>
    <child link="torus"/>
    <origin xyz="0 0 0.19"/>
  </joint>
</robot>
