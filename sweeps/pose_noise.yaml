# Monte-Carlo over the object's start pose: every trial draws the object's offset (dx, dy, dyaw) uniformly within
# object.pose_variation (its half-ranges); the grid widens those half-ranges. The report also bins success and the
# metrics by the offset each trial drew, pooled over the points. Ground-truth perception (the oracle).
# Default: 9 points x 6 trials = 54 HRC oracle trials, about 3-5 min on 2 cores (~5 s per trial on one core).
# Scale up with --trials 50 (about 450 trials: 20-40 min on 2 cores, or a Ray cluster).
name: pose_noise
description: >-
  How the HRC follower copes with the object's start pose: success and metrics against the half-ranges of the
  per-trial uniform variation of the object's position (x and y together) and yaw, and against the offset each
  trial drew.
task: ../tasks/bolt_nut.yaml
condition: hrc
trials: 6
seed: 0
set: [perception.mode=ground_truth]   # the oracle
grid:
  "object.pose_variation.x, object.pose_variation.y": [0.0, 0.03, 0.06]   # [m]
  object.pose_variation.yaw: [0.0, 0.3, 0.6]                              # [rad]
