# Homing: back to Franka's ready pose in joint space, keeping clear of the human.
name: home
description: return to the home configuration
resolution: lexicographic
levels:
  - tasks:
      - {name: posture, type: posture, target: home, gain: 1.5, max_speed: 1.0}
constraints:
  - {type: joint_limits, margin: 0.02}
  - {type: velocity_limits, scale: 0.8}
  - {type: acceleration_limits}
  - {type: human_distance, min_distance: 0.10}
blend_time: 0.2
