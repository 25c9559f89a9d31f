# How the HRC follower copes with its sensors: success and the Table I metrics against the severity of every lab
# error model at once (docs/sensing.md): depth (both cameras), keypoints, tactile taxels and calibration, each at
# 0, 0.5, 1, 2 and 4 times its lab defaults (scale 1 is realism lab as declared). The force map is the one fitted
# at scale 1, as a robot keeps its calibration while its sensors get better or worse.
# Default: 5 points x 8 trials = 40 HRC pipeline trials, about 6-8 min on 2 cores. Scale one model alone with
# --set perception.errors.<model>.scale=... and a grid on another; --trials 40 tightens the intervals.
name: sensing
description: >-
  The HRC follower's success and Table I metrics against the severity of the sensors' error models (every lab
  model scaled together: 0 = exact readings under the lab pipeline, 1 = the lab defaults).
task: ../tasks/bolt_nut.yaml
condition: hrc
trials: 8
seed: 0
set: [perception.realism=lab]
grid:
  "perception.errors.depth.tracking.scale, perception.errors.depth.detection.scale, perception.errors.keypoints.scale, perception.errors.tactile.scale, perception.errors.calibration.scale": [0.0, 0.5, 1.0, 2.0, 4.0]
