# The friction coefficient mu of the friction-cone criterion -> success and grasp correction. The objects' own
# friction is a property of the scene's MJCF geoms, not a task-file key, and the grip-force task's mu lives in the
# stack files (stacks/grasp.yaml, stacks/manipulate.yaml), which a task override cannot reach; what the task file
# exposes is mu as the threshold of its three slip_ratio guards (|f_t| / f_n, slip when above mu): grasp ->
# pregrasp (unstable grasp), grasp -> manipulate (the criterion holds) and manipulate -> grasp (contact recovery).
# The grid sets all three to the same mu. Ground-truth perception (the oracle), so only the criterion varies.
# Default: 5 points x 10 trials = 50 HRC oracle trials, about 3-4 min on 2 cores (~5 s per trial on one core).
# Scale up with --trials 40 and a finer grid of mu.
name: friction
description: >-
  How the HRC follower's success and grasp correction depend on the friction coefficient mu that its
  friction-cone criterion assumes (the slip_ratio guard thresholds; the paper's mu is 0.75).
task: ../tasks/bolt_nut.yaml
condition: hrc
trials: 10
seed: 0
set: [perception.mode=ground_truth]   # the oracle
grid:
  "transitions[4].when[1].above, transitions[5].when[1].below, transitions[6].when[0].above": [0.3, 0.5, 0.75, 1.0, 1.5]
