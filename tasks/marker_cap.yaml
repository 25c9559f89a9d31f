# Task 2 (disassembly): the leader holds a whiteboard marker from its bottom, the follower grips the cap and lifts,
# the leader pulls the marker down out of its cap (8 N press fit), shows an open palm, both go home (Fig. 10).
name: marker_cap
label: "Task 2: pull a marker off its cap"
scene: marker_cap
perception:                # the paper's three pipelines; mode: ground_truth is the declared oracle
  mode: pipeline
  tracking:                # skeleton tracking, tracking camera (paper III-B)
    rate: 5.0              # [Hz] (paper)
    delay: 0.1             # processing latency [s]; an assumption, not cited (docs/tasks.md#timing-sources)
    pixel_noise: 0.5       # [px]
    depth_noise: 0.004     # [m], a RealSense D435 at about 1 m
    surface_offset: 0.035  # joint centre behind the visible limb surface [m]
    depth_band: [0.3, 3.0] # [m]
    cutoff: 0.5            # [Hz] at rest; the One Euro filter (Casiez 2012) opens it with speed (docs/sensing.md)
    speed_gain: 3.0        # [Hz per m/s]: about 3.5 Hz at 1 m/s, an open palm's raise
    median_frames: 3       # a 2-D detector's isolated outlier does not pass
    bone_tolerance: 0.6    # keypoint errors of a few cm on both ends of a 0.25 m forearm (docs/sensing.md)
    calibration_frames: 5  # the leader stands still at home for the first second (leader.start_delay)
    hold_rise: 0.12        # [m]; the leader raises the wrist 0.2 m
    palm_above_shoulder: -0.2   # [m]: open palm with the wrist at most 0.2 m below the shoulder (midway between
                                # the hold-up pose, 0.38 m below, and the open palm, level with it)
    home_radius: 0.18      # [m]: half the way to the hold-up pose (0.36 m from home); the filtered wrist's error
                           # at rest is 4 cm median, 10 cm at the 90th percentile under realism lab
    duplicate_radius: 0.1  # [m]: a left/right pair this close is one detection reported twice (an inversion)
    hysteresis: 0.04       # [m]: a gesture seen holds until 4 cm past its threshold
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
  start_delay: 1.0        # [s]: the tracker's calibration frames (perception.tracking.calibration_frames)
  reach_time: 1.2
  lift_time: 1.0
  hold_height: 0.12
  action: {type: pull, distance: 0.05, duration: 1.0}
  action_delay: 0.5
  palm_time: 1.0
  home_time: 1.2
  variability: {timing_sd: 0.08, position_sd: 0.008}
human_follower:            # the HHC follower (docs/human_follower.md); no value is fitted to the paper's Table I
  reaction_time:           # visual reaction time: seen cue -> onset of the response, drawn per response [s]
    type: ex_gaussian      # Gaussian + exponential (Hohle 1965; Luce 1986)
    mu: 0.18               # mean mu + tau = 0.23 s: mean visual simple RT 231 ms, 1469 adults (Woods et al. 2015)
    sigma: 0.02            # assumption
    tau: 0.05              # assumption
  contact_latency:         # felt contact -> onset of the lift, drawn per grasp [s]
    type: ex_gaussian      # as reaction_time
    mu: 0.15               # intended grip changes triggered by touch take at least about twice the 74 ms of the
                           # automatic slip response (Johansson & Westling 1987)
    sigma: 0.015           # assumption
    tau: 0.03              # assumption
  fitts_a: 0.1             # [s], assumption (intercepts differ widely between studies: MacKenzie 1992)
  fitts_b: 0.1             # [s/bit], index of performance about 10 bits/s in reciprocal tapping (Fitts 1954)
  target_width: 0.021      # W of Fitts' law [m]: object.width
  movement_time_cv: 0.1    # assumption; timing variability grows with the movement time (Schmidt et al. 1979)
  endpoint_noise: 0.03     # assumption; endpoint scatter grows with the amplitude (Schmidt et al. 1979;
                           # signal-dependent noise: Harris & Wolpert 1998)
  grasp_noise: 0.004       # [m], assumption
  grip_baseline: 2.0       # [N per digit], assumption; grip = offset + gain x load (Flanagan & Wing 1995)
  grip_safety_margin: 1.4  # assumption; grip kept above the slip force by a safety margin (Johansson & Westling 1984)
  max_grip: 20.0           # [N per digit], assumption
  perception:              # perception/human.py
    visual_delay: 0.11     # [s], the hand follows a target's new position after about 110 ms (Brenner & Smeets 1997)
    position_noise: 0.005  # [m], assumption
    axis_noise: 0.05       # [rad], assumption
    tactile_delay: 0.074   # [s], slip -> grip force increase after 74 +- 9 ms (Johansson & Westling 1987)
  transitions:             # its own decision rules (docs/human_follower.md#decision-rules). Seen cues need no dwell:
                           # the reaction time is the delay. 0.5 splits a 0/1 signal, grip_margin 0 is the slip
                           # limit, task_progress 0.999 is "not done"; the dwell times are assumptions
    - {from: home, to: pregrasp, cause: sees the leader hold the object up,
       when: [{signal: leader_holding_up, above: 0.5}]}
    - {from: pregrasp, to: home, cause: sees no object (withdraw),
       when: [{signal: at_target, above: 0.5, for: 2.0}, {signal: object_visible, below: 0.5, for: 2.0}]}
    - {from: pregrasp, to: grasp, cause: over the object and sees it,
       when: [{signal: at_target, above: 0.5}, {signal: object_visible, above: 0.5}]}
    - {from: grasp, to: pregrasp, cause: closed on nothing, when: [{signal: grasp_failed, above: 0.5}]}
    - {from: grasp, to: pregrasp, cause: feels it keep slipping (re-place the fingers),
       when: [{signal: grasp_established, above: 0.5, for: 1.0}, {signal: grip_margin, below: 0.0, for: 1.0}]}
    - {from: grasp, to: manipulate, cause: feels both digits on it and no slip,
       when: [{signal: grasp_established, above: 0.5}, {signal: grip_margin, above: 0.0}]}
    - {from: manipulate, to: grasp, cause: it left the hand (regrasp),
       when: [{signal: contact_left, below: 0.5, for: 0.1}, {signal: contact_right, below: 0.5, for: 0.1},
              {signal: task_progress, below: 0.999}]}
    - {from: manipulate, to: release, cause: sees the open palm, when: [{signal: leader_open_palm, above: 0.5}]}
    - {from: manipulate, to: release, cause: sees the leader done and back at home,
       when: [{signal: leader_at_home, above: 0.5}, {signal: task_progress, above: 0.999}]}
    - {from: release, to: home, cause: sees the leader back at home, when: [{signal: leader_at_home, above: 0.5}]}
states:
  home: {kind: home, stack: home}
  pregrasp: {kind: pregrasp, stack: pregrasp, height_factor: 4.0, move_time: 1.6}
  grasp: {kind: grasp, stack: grasp, approach_height: 0.06, squeeze: 0.006, move_time: 1.2}
  manipulate: {kind: manipulate, stack: manipulate, lift_factor: 2.0, move_time: 1.2}
  release: {kind: release, stack: release}
initial: home
# The guards' dwell times (for:) are margins, not derived: on this noise model no false gesture was perceived in the
# states whose guards read one, over 80 HRC trials (scripts/false_gestures.py; docs/tasks.md#timing-sources).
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
# Table I reads the follower's wrist from the simulator (truth) or, as the paper does, through the skeleton-tracking
# chain above (tracker); the report shows both either way (docs/metrics.md, "Where the data comes from").
metrics: {source: truth}
