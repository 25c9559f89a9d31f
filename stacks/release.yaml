# Release: hold the hand where it is while the gripper opens.
name: release
description: open the gripper, hold the pose
resolution: lexicographic
levels:
  - tasks:
      - {name: ee, type: cartesian, frame: tcp, orientation_mask: [1, 1, 0], orientation_frame: target, gain: 4.0, max_speed: 0.1}
  - tasks:
      - {name: centering, type: joint_limit_avoidance, gain: 1.0, weight: 0.03}
constraints:
  - {type: joint_limits, margin: 0.02}
  - {type: velocity_limits, scale: 0.5}
  - {type: acceleration_limits}
blend_time: 0.2
