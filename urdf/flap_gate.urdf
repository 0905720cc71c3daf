<?xml version="1.0"?>
<!-- A flap gate: a crossbar (meant to be pinned) and an aluminium flap (2700 kg/m^3)
     hanging from a horizontal hinge about y just under it, open to the flow below. Flow along +x swings the flap's
     bottom downstream, which is negative about +y: it may swing to -0.5 rad, and its
     stop holds it at +0.05 rad upstream. -->
<robot name="flap_gate">
  <link name="bar">
    <inertial>
      <origin xyz="0 0 0.116"/>
      <mass value="0.3"/>
      <inertia ixx="0.00025" ixy="0" ixz="0" iyy="0.00002" iyz="0" izz="0.00025"/>
    </inertial>
    <collision name="bar_box">
      <origin xyz="0 0 0.116"/>
      <geometry><box size="0.024 0.1 0.02"/></geometry>
    </collision>
  </link>
  <link name="flap">
    <inertial>
      <origin xyz="0 0 -0.04"/>
      <mass value="0.2592"/>
      <inertia ixx="0.000354" ixy="0" ixz="0" iyy="0.000140" iyz="0" izz="0.000216"/>
    </inertial>
    <collision name="flap_plate">
      <origin xyz="0 0 -0.04"/>
      <geometry><box size="0.012 0.09 0.08"/></geometry>
    </collision>
  </link>
  <joint name="hinge" type="revolute">
    <parent link="bar"/>
    <child link="flap"/>
    <origin xyz="0 0 0.1"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.5" upper="0.05" effort="100" velocity="10"/>
  </joint>
</robot>
