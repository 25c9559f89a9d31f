# The pre-grasping stack resolved as one QP (paper Eq. 4-5): the 5-D Cartesian task is a hard equality, the
# secondary tasks are soft with their alpha weights.
name: pregrasp_weighted
description: pregrasp, weighted resolution
resolution: weighted
levels:
  - tasks:
      - {name: ee, type: cartesian, frame: tcp, orientation_mask: [1, 1, 0], gain: 2.0, max_speed: 0.4}
  - tasks:
      - {name: manipulability, type: manipulability, form: paper_eq7, gain: 1.0, weight: 0.01}
      - {name: centering, type: joint_limit_avoidance, gain: 1.0, weight: 0.001}
      - {name: damping, type: regularization, weight: 1.0e-4}
constraints:
  - {type: joint_limits, margin: 0.02}
  - {type: velocity_limits, scale: 0.8}
  - {type: acceleration_limits}
blend_time: 0.2
