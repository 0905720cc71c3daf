<!-- Found by `fluidrig bench fuzz` (issue 22): two small boxes joined 1e9 m apart; the
     boundary volumes' dense grid over their box asked the allocator for more than it
     had and the process aborted (SIGABRT) in the middle of a spawn. -->
<robot name="far">
  <link name="a"><inertial><mass value="0.05"/><inertia ixx="1e-5" iyy="1e-5" izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><box size="0.08 0.08 0.08"/></geometry></collision></link>
  <link name="b"><inertial><mass value="0.05"/><inertia ixx="1e-5" iyy="1e-5" izz="1e-5" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><box size="0.08 0.08 0.08"/></geometry></collision></link>
  <joint name="j" type="fixed"><parent link="a"/><child link="b"/><origin xyz="1e9 0 1e9"/></joint>
</robot>
