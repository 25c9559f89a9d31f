<!--
  Kinematic human partner: pelvis fixed to the floor, torso, head, two arms (shoulder 3 DoF, elbow, forearm
  pronation, wrist 2 DoF, hand). Frame: x forward, y to the person's left, z up, origin on the floor under the pelvis.
  Segment lengths for a 1.75 m adult from Drillis and Contini (1966) ratios (upper arm 0.186 H, forearm 0.146 H,
  hand 0.108 H); masses from Dempster's segment fractions for a 75 kg adult.

  The arms are driven kinematically by stiff position servos with gravity compensation (the person's own motor
  control); the scene attaches this file once per person with a name prefix (leader_, follower_). 18 sites sit at the
  COCO-18 keypoints. The geoms are visual only (contype 0): the robot keeps its distance through the controller's
  minimum-distance constraint, and held objects are attached to a hand by a weld equality.
-->
<mujoco model="human">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="human">
      <geom type="capsule" contype="0" conaffinity="0" group="1" rgba="0.85 0.68 0.55 1" density="1000"/>
      <site type="sphere" size="0.012" group="5" rgba="1 0 0 1"/>
      <joint type="hinge" damping="2" armature="0.05" actuatorgravcomp="true"/>
      <position kp="400" kv="40" forcerange="-150 150"/>
      <default class="human_distal">
        <joint damping="0.5" armature="0.01"/>
        <position kp="120" kv="8" forcerange="-40 40"/>
      </default>
      <default class="fingertip">
        <!-- finger pulp: soft, high friction (skin on plastic or metal, mu ~ 0.6-1.0) -->
        <geom type="box" size="0.009 0.003 0.012" pos="0 0.004 0.045" contype="0" conaffinity="0" condim="6"
              friction="0.9 0.02 0.0005" solref="0.006 1" solimp="0.9 0.99 0.002" priority="1" mass="0.005"
              rgba="0.9 0.7 0.6 1"/>
      </default>
      <default class="clothes">
        <geom rgba="0.25 0.35 0.55 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="pelvis" pos="0 0 0.95" childclass="human">
      <geom class="clothes" name="pelvis" size="0.13 0.05" fromto="0 -0.08 0 0 0.08 0"/>
      <site name="r_hip" pos="0 -0.09 -0.04"/>
      <site name="l_hip" pos="0 0.09 -0.04"/>
      <geom class="clothes" name="r_thigh" size="0.065" fromto="0 -0.09 -0.06 0 -0.09 -0.45"/>
      <geom class="clothes" name="l_thigh" size="0.065" fromto="0 0.09 -0.06 0 0.09 -0.45"/>
      <site name="r_knee" pos="0 -0.09 -0.47"/>
      <site name="l_knee" pos="0 0.09 -0.47"/>
      <geom class="clothes" name="r_shank" size="0.05" fromto="0 -0.09 -0.49 0 -0.09 -0.85"/>
      <geom class="clothes" name="l_shank" size="0.05" fromto="0 0.09 -0.49 0 0.09 -0.85"/>
      <site name="r_ankle" pos="0 -0.09 -0.87"/>
      <site name="l_ankle" pos="0 0.09 -0.87"/>
      <body name="torso" pos="0 0 0.05">
        <inertial mass="30" pos="0 0 0.25" diaginertia="1.2 1.0 0.4"/>
        <geom class="clothes" name="torso" size="0.12" fromto="0 -0.07 0.12 0 0.07 0.12"/>
        <geom class="clothes" name="chest" size="0.12" fromto="0 -0.08 0.32 0 0.08 0.32"/>
        <site name="neck" pos="0 0 0.50"/>
        <body name="head" pos="0 0 0.55">
          <inertial mass="5" pos="0 0 0.07" diaginertia="0.03 0.03 0.02"/>
          <geom name="neck" size="0.045" fromto="0 0 -0.04 0 0 0.04"/>
          <geom name="head" type="sphere" size="0.1" pos="0.01 0 0.12"/>
          <site name="nose" pos="0.105 0 0.11"/>
          <site name="r_eye" pos="0.09 -0.033 0.145"/>
          <site name="l_eye" pos="0.09 0.033 0.145"/>
          <site name="r_ear" pos="0.005 -0.085 0.12"/>
          <site name="l_ear" pos="0.005 0.085 0.12"/>
        </body>
        <!-- right arm (dominant) -->
        <body name="r_upperarm" pos="0 -0.19 0.44" gravcomp="1">
          <inertial mass="2.1" pos="0 0 -0.14" diaginertia="0.013 0.013 0.002"/>
          <joint name="r_shoulder_flex" axis="0 -1 0" range="-0.8 3.0"/>
          <joint name="r_shoulder_abd" axis="-1 0 0" range="-0.4 2.6"/>
          <joint name="r_shoulder_rot" axis="0 0 1" range="-1.6 1.6"/>
          <site name="r_shoulder" pos="0 0 0"/>
          <geom class="clothes" name="r_upperarm" size="0.045" fromto="0 0 -0.02 0 0 -0.29"/>
          <body name="r_forearm" pos="0 0 -0.325" gravcomp="1">
            <inertial mass="1.2" pos="0 0 -0.11" diaginertia="0.006 0.006 0.001"/>
            <joint name="r_elbow" axis="0 -1 0" range="0 2.6"/>
            <joint name="r_pronation" class="human_distal" axis="0 0 1" range="-1.6 1.6"/>
            <site name="r_elbow" pos="0 0 0"/>
            <geom name="r_forearm" size="0.035" fromto="0 0 -0.02 0 0 -0.24"/>
            <body name="r_hand" pos="0 0 -0.255" gravcomp="1">
              <inertial mass="0.45" pos="0 0 -0.07" diaginertia="0.001 0.001 0.0004"/>
              <joint name="r_wrist_flex" class="human_distal" axis="0 -1 0" range="-1.2 1.2"/>
              <joint name="r_wrist_dev" class="human_distal" axis="1 0 0" range="-0.5 0.6"/>
              <site name="r_wrist" pos="0 0 0"/>
              <geom name="r_palm" type="box" size="0.012 0.04 0.05" pos="0 0 -0.06"/>
              <geom name="r_fingers" type="box" size="0.01 0.038 0.035" pos="0.005 0 -0.14"/>
              <!-- the fingers' grip: a point that can twist the held object about the hand's y axis
                   (fingers rolling a bolt); held objects are welded to this body -->
              <!-- pinch: two finger pads beyond the fingertips closing along the palm normal, like a parallel
                   gripper (same pad layout as the Panda's fingers, so the same tactile plates fit); inert
                   (contype 0) unless the scene makes this person a follower -->
              <site name="r_pinch" pos="0 0 -0.2" size="0.005"/>
              <body name="r_thumb" pos="0 0 -0.155" xyaxes="0 1 0 1 0 0">
                <inertial mass="0.01" pos="0 0.004 0.045" diaginertia="1e-6 1e-6 1e-6"/>
                <joint name="r_thumb" type="slide" axis="0 1 0" range="0 0.03" damping="1" armature="0.001"
                       actuatorgravcomp="false"/>
                <geom name="r_thumb_pad" class="fingertip"/>
              </body>
              <body name="r_index" pos="0 0 -0.155" xyaxes="0 -1 0 -1 0 0">
                <inertial mass="0.01" pos="0 0.004 0.045" diaginertia="1e-6 1e-6 1e-6"/>
                <joint name="r_index" type="slide" axis="0 1 0" range="0 0.03" damping="1" armature="0.001"
                       actuatorgravcomp="false"/>
                <geom name="r_index_pad" class="fingertip"/>
              </body>
              <body name="r_grip" pos="0.03 0 -0.09">
                <inertial mass="0.01" pos="0 0 0" diaginertia="1e-6 1e-6 1e-6"/>
                <joint name="r_grip_twist" class="human_distal" axis="0 1 0" damping="0.01" armature="0.001"
                       actuatorgravcomp="false"/>
                <site name="r_grip" size="0.006"/>
              </body>
            </body>
          </body>
        </body>
        <!-- left arm -->
        <body name="l_upperarm" pos="0 0.19 0.44" gravcomp="1">
          <inertial mass="2.1" pos="0 0 -0.14" diaginertia="0.013 0.013 0.002"/>
          <joint name="l_shoulder_flex" axis="0 -1 0" range="-0.8 3.0"/>
          <joint name="l_shoulder_abd" axis="1 0 0" range="-0.4 2.6"/>
          <joint name="l_shoulder_rot" axis="0 0 -1" range="-1.6 1.6"/>
          <site name="l_shoulder" pos="0 0 0"/>
          <geom class="clothes" name="l_upperarm" size="0.045" fromto="0 0 -0.02 0 0 -0.29"/>
          <body name="l_forearm" pos="0 0 -0.325" gravcomp="1">
            <inertial mass="1.2" pos="0 0 -0.11" diaginertia="0.006 0.006 0.001"/>
            <joint name="l_elbow" axis="0 -1 0" range="0 2.6"/>
            <joint name="l_pronation" class="human_distal" axis="0 0 -1" range="-1.6 1.6"/>
            <site name="l_elbow" pos="0 0 0"/>
            <geom name="l_forearm" size="0.035" fromto="0 0 -0.02 0 0 -0.24"/>
            <body name="l_hand" pos="0 0 -0.255" gravcomp="1">
              <inertial mass="0.45" pos="0 0 -0.07" diaginertia="0.001 0.001 0.0004"/>
              <joint name="l_wrist_flex" class="human_distal" axis="0 -1 0" range="-1.2 1.2"/>
              <joint name="l_wrist_dev" class="human_distal" axis="-1 0 0" range="-0.5 0.6"/>
              <site name="l_wrist" pos="0 0 0"/>
              <geom name="l_palm" type="box" size="0.012 0.04 0.05" pos="0 0 -0.06"/>
              <geom name="l_fingers" type="box" size="0.01 0.038 0.035" pos="0.005 0 -0.14"/>
              <!-- the fingers' grip: a point that can twist the held object about the hand's y axis
                   (fingers rolling a bolt); held objects are welded to this body -->
              <!-- pinch: two finger pads beyond the fingertips closing along the palm normal, like a parallel
                   gripper (same pad layout as the Panda's fingers, so the same tactile plates fit); inert
                   (contype 0) unless the scene makes this person a follower -->
              <site name="l_pinch" pos="0 0 -0.2" size="0.005"/>
              <body name="l_thumb" pos="0 0 -0.155" xyaxes="0 1 0 1 0 0">
                <inertial mass="0.01" pos="0 0.004 0.045" diaginertia="1e-6 1e-6 1e-6"/>
                <joint name="l_thumb" type="slide" axis="0 1 0" range="0 0.03" damping="1" armature="0.001"
                       actuatorgravcomp="false"/>
                <geom name="l_thumb_pad" class="fingertip"/>
              </body>
              <body name="l_index" pos="0 0 -0.155" xyaxes="0 -1 0 -1 0 0">
                <inertial mass="0.01" pos="0 0.004 0.045" diaginertia="1e-6 1e-6 1e-6"/>
                <joint name="l_index" type="slide" axis="0 1 0" range="0 0.03" damping="1" armature="0.001"
                       actuatorgravcomp="false"/>
                <geom name="l_index_pad" class="fingertip"/>
              </body>
              <body name="l_grip" pos="0.03 0 -0.09">
                <inertial mass="0.01" pos="0 0 0" diaginertia="1e-6 1e-6 1e-6"/>
                <joint name="l_grip_twist" class="human_distal" axis="0 1 0" damping="0.01" armature="0.001"
                       actuatorgravcomp="false"/>
                <site name="l_grip" size="0.006"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <tendon>
    <fixed name="r_pinch"><joint joint="r_thumb" coef="0.5"/><joint joint="r_index" coef="0.5"/></fixed>
    <fixed name="l_pinch"><joint joint="l_thumb" coef="0.5"/><joint joint="l_index" coef="0.5"/></fixed>
  </tendon>

  <equality>
    <joint name="r_pinch_coupling" joint1="r_thumb" joint2="r_index" solref="0.005 1"/>
    <joint name="l_pinch_coupling" joint1="l_thumb" joint2="l_index" solref="0.005 1"/>
  </equality>

  <actuator>
    <!-- pinch opening per pad [m]; the grip force limit (forcerange) is set at run time from the load -->
    <position name="r_pinch" tendon="r_pinch" kp="3000" kv="30" ctrlrange="0 0.03" forcerange="-40 40"/>
    <position name="l_pinch" tendon="l_pinch" kp="3000" kv="30" ctrlrange="0 0.03" forcerange="-40 40"/>
    <position name="r_shoulder_flex" class="human" joint="r_shoulder_flex" ctrlrange="-0.8 3.0"/>
    <position name="r_shoulder_abd" class="human" joint="r_shoulder_abd" ctrlrange="-0.4 2.6"/>
    <position name="r_shoulder_rot" class="human" joint="r_shoulder_rot" ctrlrange="-1.6 1.6"/>
    <position name="r_elbow" class="human" joint="r_elbow" ctrlrange="0 2.6"/>
    <position name="r_pronation" class="human_distal" joint="r_pronation" ctrlrange="-1.6 1.6"/>
    <position name="r_wrist_flex" class="human_distal" joint="r_wrist_flex" ctrlrange="-1.2 1.2"/>
    <position name="r_wrist_dev" class="human_distal" joint="r_wrist_dev" ctrlrange="-0.5 0.6"/>
    <!-- finger twist: a velocity servo whose torque limit is the task file's declared twisting torque -->
    <velocity name="r_grip_twist" joint="r_grip_twist" kv="0.2" forcerange="-0.3 0.3"/>
    <position name="l_shoulder_flex" class="human" joint="l_shoulder_flex" ctrlrange="-0.8 3.0"/>
    <position name="l_shoulder_abd" class="human" joint="l_shoulder_abd" ctrlrange="-0.4 2.6"/>
    <position name="l_shoulder_rot" class="human" joint="l_shoulder_rot" ctrlrange="-1.6 1.6"/>
    <position name="l_elbow" class="human" joint="l_elbow" ctrlrange="0 2.6"/>
    <position name="l_pronation" class="human_distal" joint="l_pronation" ctrlrange="-1.6 1.6"/>
    <position name="l_wrist_flex" class="human_distal" joint="l_wrist_flex" ctrlrange="-1.2 1.2"/>
    <position name="l_wrist_dev" class="human_distal" joint="l_wrist_dev" ctrlrange="-0.5 0.6"/>
    <velocity name="l_grip_twist" joint="l_grip_twist" kv="0.2" forcerange="-0.3 0.3"/>
  </actuator>
</mujoco>
