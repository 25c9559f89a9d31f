<!--
  Task 2 (disassembly): pull a marker off its cap. A whiteboard marker: barrel 19 mm diameter, 120 mm long, 16 g;
  cap 21 mm diameter, 50 mm long, 6 g. The cap is a free body held on the barrel by the "cap_fit" weld; the
  press fit's retention force (custom numeric cap_retention_force [N]) releases the weld once the axial force it
  carries exceeds it (isot_cli.models.couplings).
-->
<mujoco model="isot_marker_cap">
  <include file="workcell.xml"/>
  <default>
    <!-- conaffinity 3: touched by the robot (group 1) and by a human follower's finger pads (group 2) -->
    <default class="plastic">
      <geom contype="1" conaffinity="3" condim="4" friction="0.9 0.01 0.0002" solref="0.004 1"/>
    </default>
  </default>
  <custom>
    <numeric name="cap_retention_force" data="8.0"/>
  </custom>
  <worldbody>
    <body name="marker" pos="0.479 0.361 0.0">
      <freejoint name="marker_free"/>
      <geom name="marker_barrel" class="plastic" type="cylinder" size="0.0095 0.06" pos="0 0 0.06" mass="0.016"
            rgba="0.95 0.95 0.95 1"/>
      <site name="marker_base" pos="0 0 0.01" size="0.004" group="4"/>
    </body>
    <body name="cap" pos="0.479 0.361 0.145">
      <freejoint name="cap_free"/>
      <geom name="cap" class="plastic" type="cylinder" size="0.0105 0.025" mass="0.006" rgba="0.1 0.3 0.9 1"/>
      <site name="cap_center" size="0.004" group="4"/>
    </body>
  </worldbody>
  <contact>
    <exclude body1="marker" body2="cap"/>
  </contact>
  <equality>
    <weld name="cap_fit" body1="marker" body2="cap" solref="0.004 1"/>
    <weld name="leader_grip" body1="leader_r_grip" solref="0.02 1" body2="marker" active="false"/>
  </equality>
</mujoco>
