# The comparative case study of the paper (Section V, Table I): both tasks, human-human and human-robot, five
# trials each. Trial k of a task sees the same object pose and the same leader variation in both conditions.
name: katyara2022_table1
tasks: [bolt_nut, marker_cap]
conditions: [HHC, HRC]
trials: 5
seed: 0
