# The three visuo-tactile fusion topologies of the paper's Section I (docs/fusion.md) on both tasks, HRC, with the
# task files' perception pipelines (realism ideal; --set perception.realism=lab adds the lab's sensor errors). Only
# the manipulate state's stack differs between the arms; trial k of a task sees the same object pose and leader draw
# in every arm.
name: fusion_topologies
tasks: [bolt_nut, marker_cap]
trials: 40
seed: 0
overrides: []
arms:
  traded:
    description: the paper's own - vision holds the hand, touch the grip; switched on f_c >= threshold
    overrides: []
  hybrid:
    description: touch on the horizontal directions, vision on the height and the orientation
    overrides: [states.manipulate.stack=manipulate_hybrid]
  shared:
    description: touch and vision both on the three translations, blended by their weights
    overrides: [states.manipulate.stack=manipulate_shared]
