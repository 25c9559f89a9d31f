<!--
  Task 1 (assembly): screw a bolt into a nut. ISO 4017 M16 x 80 hex bolt (24 mm across flats, pitch 2 mm, about
  150 g) and ISO 4032 M16 nut (13 mm high, about 33 g); hexagons as cylinders of the mean radius. The leader holds
  the bolt from its base, the follower grips the nut; the thread is a hinge coupled to a slide by the pitch
  (joint equality: travel = pitch / (2 pi) * spin), so turning the bolt against the held nut draws them together.
-->
<mujoco model="isot_bolt_nut">
  <include file="workcell.xml"/>
  <default>
    <!-- conaffinity 3: touched by the robot (group 1) and by a human follower's finger pads (group 2) -->
    <default class="steel">
      <geom contype="1" conaffinity="3" condim="4" friction="0.8 0.01 0.0002" rgba="0.7 0.7 0.72 1"
            solref="0.004 1"/>
    </default>
  </default>
  <worldbody>
    <body name="bolt" pos="0.479 0.361 0.0">
      <freejoint name="bolt_free"/>
      <geom name="bolt_head" class="steel" type="cylinder" size="0.0132 0.005" pos="0 0 0.005" mass="0.032"/>
      <geom name="bolt_shank" class="steel" type="cylinder" size="0.008 0.04" pos="0 0 0.05" mass="0.118"/>
      <site name="bolt_base" pos="0 0 0.005" size="0.004" group="4"/>
      <body name="nut" pos="0 0 0.0775">
        <!-- thread friction: self-locking (0.02 N m running torque) and viscous --><joint name="nut_spin" type="hinge" axis="0 0 1" damping="0.002" frictionloss="0.02"/>
        <joint name="nut_travel" type="slide" axis="0 0 1" range="-0.0665 0.0" damping="0.5"/>
        <geom name="nut" class="steel" type="cylinder" size="0.0132 0.0065" mass="0.033" rgba="0.75 0.7 0.5 1"/>
        <site name="nut_center" size="0.004" group="4"/>
      </body>
    </body>
  </worldbody>
  <equality>
    <!-- right-hand thread, pitch 2 mm: 3.1831e-4 m/rad -->
    <joint name="thread" joint1="nut_travel" joint2="nut_spin" polycoef="0 3.1831e-4 0 0 0"
           solref="0.002 1" solimp="0.99 0.999 0.0001"/>
    <weld name="leader_grip" body1="leader_r_grip" solref="0.02 1" body2="bolt" active="false"/>
  </equality>
</mujoco>
