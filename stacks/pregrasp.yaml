# Pre-grasping (paper III-A, Algorithm 1): a 5-D primary Cartesian task (position + tilt, yaw free, m = 5 < n = 7)
# with the manipulability measure and joint-limit avoidance as soft secondary tasks in its null space, damped in the
# same level (docs/stacks.md, "Two consequences for authoring": they fill the null space exactly).
name: pregrasp
description: approach above the leader's wrist with the hand pointing down
resolution: lexicographic
levels:
  - tasks:
      - {name: ee, type: cartesian, frame: tcp, orientation_mask: [1, 1, 0], gain: 2.0, weight: 1.0,
         max_speed: 0.4, max_angular_speed: 1.0}
  - tasks:
      - {name: manipulability, type: manipulability, form: paper_eq7, gain: 0.2, weight: 0.01}
      - {name: centering, type: joint_limit_avoidance, gain: 1.0, weight: 0.01}
      - {name: damping, type: regularization, weight: 0.002}
constraints:
  - {type: joint_limits, margin: 0.02}
  - {type: velocity_limits, scale: 0.8}
  - {type: acceleration_limits}
  - {type: self_collision, margin: 0.005}
  - {type: human_distance, min_distance: 0.05, robot_links: [forearm, wrist]}
blend_time: 0.2
