# Task 2 (disassembly): the leader holds a whiteboard marker from its bottom, the follower grips the cap and lifts,
# the leader pulls the marker down out of its cap (8 N press fit), shows an open palm, both go home (Fig. 10).
name: marker_cap
label: "Task 2: pull a marker off its cap"
scene: marker_cap
perception:                # the paper's three pipelines; mode: ground_truth is the declared oracle
  mode: pipeline
  tracking:                # skeleton tracking, tracking camera (paper III-B)
    rate: 5.0              # [Hz] (paper)
    delay: 0.1             # processing latency [s]
    pixel_noise: 0.5       # [px]
    depth_noise: 0.004     # [m], a RealSense D435 at about 1 m
    surface_offset: 0.035  # joint centre behind the visible limb surface [m]
    depth_band: [0.3, 3.0] # [m]
    cutoff: 2.0            # [Hz]
    bone_tolerance: 0.3
    hold_rise: 0.15        # [m]
    palm_below_shoulder: -0.15  # [m]
    home_radius: 0.04      # [m]
    active: all
  detection:               # eye-in-hand object detection (paper III-C)
    rate: 25.0             # [Hz] (paper)
    delay: 0.04            # [s]
    object_class: marker_cap
    active: [pregrasp, grasp]
  tactile:                 # finger-pad tactile sensors (paper III-D)
    delay: 0.001           # [s]
    cone: coulomb
    active: all
  actuator_delay: 0.001    # action loop latency [s]
object:
  body: marker
  grasp_body: cap
  grasp_site: cap_center
  base_site: marker_base
  width: 0.021             # cap diameter [m]
  pose_variation: {x: 0.03, y: 0.03, yaw: 0.3}
leader:
  arm: right
  start_delay: 0.5
  reach_time: 1.2
  lift_time: 1.0
  hold_height: 0.12
  action: {type: pull, distance: 0.05, duration: 1.0}
  action_delay: 0.5
  palm_time: 1.0
  home_time: 1.2
  variability: {timing_sd: 0.08, position_sd: 0.008}
human_follower:            # the HHC follower's left arm; literature values, none fitted to the paper's Table I
  reaction_time: 0.25      # visual simple reaction time, 0.18-0.35 s (Welford 1980; Luce 1986)
  fitts_a: 0.1             # Fitts' law MT = a + b log2(D/W + 1) for arm reaches (MacKenzie 1992)
  fitts_b: 0.15            # [s/bit], 0.1-0.2 for reaching and pointing (Fitts 1954; MacKenzie 1992)
  target_width: 0.02       # W: the grasped part's width [m]
  endpoint_noise: 0.03     # endpoint SD ~ 2-5 % of the amplitude: signal-dependent noise (Harris & Wolpert 1998)
  grasp_noise: 0.004       # digit placement variability, a few mm (Lukos, Ansuini & Santello 2007)
  grip_baseline: 4.0       # grip force at zero load [N] (Johansson & Westling 1984: 2-5 N)
  grip_safety_margin: 1.4  # grip force exceeds the slip force by 10-40 % (Johansson & Westling 1984)
  skin_friction: 0.9       # finger pulp on plastic/metal 0.6-1.2 (Cadoret & Smith 1996)
  max_grip: 40.0           # comfortable maximum pinch force [N] (Mathiowetz et al. 1985: 50-110 N maximum)
states:
  home: {kind: home, stack: home}
  pregrasp: {kind: pregrasp, stack: pregrasp, height_factor: 4.0, move_time: 1.6}
  grasp: {kind: grasp, stack: grasp, approach_height: 0.06, squeeze: 0.006, move_time: 1.2}
  manipulate: {kind: manipulate, stack: manipulate, lift_factor: 2.0, move_time: 1.2}
  release: {kind: release, stack: release}
initial: home
transitions:
  - {from: home, to: pregrasp, cause: leader holds the object up,
     when: [{signal: leader_holding_up, above: 0.5, for: 0.2}]}
  - {from: pregrasp, to: home, cause: no candidate object found (withdraw),
     when: [{signal: at_target, above: 0.5, for: 2.0}, {signal: object_visible, below: 0.5, for: 2.0}]}
  - {from: pregrasp, to: grasp, cause: object localized,
     when: [{signal: at_target, above: 0.5}, {signal: object_visible, above: 0.5, for: 0.2}]}
  - {from: grasp, to: pregrasp, cause: grasp failure, when: [{signal: grasp_failed, above: 0.5}]}
  - {from: grasp, to: pregrasp, cause: unstable grasp (outside the friction cone),
     when: [{signal: grasp_established, above: 0.5, for: 1.0}, {signal: slip_ratio, above: 0.75, for: 1.0}]}
  - {from: grasp, to: manipulate, cause: friction-cone criterion holds,
     when: [{signal: grasp_established, above: 0.5}, {signal: slip_ratio, below: 0.75, for: 0.1}]}
  - {from: manipulate, to: grasp, cause: friction cone violated (contact recovery),
     when: [{signal: slip_ratio, above: 0.75, for: 0.05}, {signal: task_progress, below: 0.999}]}
  - {from: manipulate, to: release, cause: open palm, when: [{signal: leader_open_palm, above: 0.5, for: 0.2}]}
  - {from: release, to: home, cause: leader back at home, when: [{signal: leader_at_home, above: 0.5, for: 0.3}]}
timeout: 40.0
