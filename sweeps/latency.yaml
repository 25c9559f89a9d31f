# Perception delays -> success and latency. The HRC follower perceives through the paper's pipelines; the grid
# sweeps the skeleton tracker's and the object detector's processing latencies (MuJoCo sensor delays).
# Default: 6 points x 8 trials = 48 pipeline trials, about 5-8 min on 2 cores (a pipeline trial is ~10 s of wall
# time on one core). Scale up with --trials 50 (Wilson half-width about 0.1 instead of 0.3) and more delays in the
# grid; on a Ray cluster with --backend ray --address HEAD:6379 (docs/sweeps.md).
name: latency
description: >-
  How the HRC follower's success and response latency degrade with the latency of its perception pipelines:
  skeleton tracking (5 Hz, paper default delay 0.1 s) and eye-in-hand detection (25 Hz, default 0.04 s).
task: ../tasks/bolt_nut.yaml
condition: hrc
trials: 8
seed: 0
grid:
  perception.tracking.delay: [0.05, 0.2, 0.4]    # [s]
  perception.detection.delay: [0.04, 0.2]        # [s]
