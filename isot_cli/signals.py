"""The named perception signals the state machine's guards read. Every perception mode (pipeline, ground truth, the
human follower's perception) provides all of them in every state but ``at_target`` and ``grasp_failed``, which the
follower itself reports (the trial adds them); ``tests/test_signals.py`` checks it."""

from __future__ import annotations

#: name -> meaning (unit). Booleans are 0/1.
SIGNALS: dict[str, str] = {
    "leader_holding_up": "the leader's active hand holds the object up off the table (0/1)",
    "leader_open_palm": "the leader shows the open-palm gesture (0/1)",
    "leader_at_home": "the leader's active arm is back at its initial posture (0/1)",
    "leader_wrist_x": "leader wrist position, robot base frame [m]",
    "leader_wrist_y": "leader wrist position, robot base frame [m]",
    "leader_wrist_z": "leader wrist height above the robot base (Z_w of Algorithm 1) [m]",
    "object_visible": "the candidate object is in the follower's detection view (0/1)",
    "object_x": "localized object (grasp point) position, robot base frame [m]",
    "object_y": "localized object (grasp point) position, robot base frame [m]",
    "object_z": "localized object (grasp point) position, robot base frame [m]",
    "object_axis_x": "localized object's axis (unit vector, robot base frame) [-]",
    "object_axis_y": "localized object's axis (unit vector, robot base frame) [-]",
    "object_axis_z": "localized object's axis (unit vector, robot base frame) [-]",
    "at_target": "the follower's hand has reached its current target (0/1)",
    "contact_left": "the left pad touches the grasped object (0/1)",
    "contact_right": "the right pad touches the grasped object (0/1)",
    "grasp_established": "both pads touch the grasped object (0/1)",
    "grasp_failed": "the follower's fingers closed without the object between them (0/1)",
    "slip_ratio": "|f_t| / f_n of the grasp contact force (the friction-cone criterion: slip when > mu) [-]",
    "grip_force": "normal force of the grasp, summed over both pads [N]",
    "task_progress": "fraction of the leader's manipulation completed: nut turns or cap travel (0..1)",
}

#: Signals only the human follower perceives (``perception/human.py``): what a person feels of their own pinch. A
#: guard may name them only in ``human_follower.transitions``.
HUMAN_SIGNALS: dict[str, str] = {
    "load_force": "load the follower's digits carry: magnitude of the summed tangential contact force (0 without "
    "contact) [N]",
    "grip_margin": "felt relative safety margin against slip, worst digit: 1 - |f_t| / (mu f_n), mu the skin's "
    "friction (1 unloaded, 0 at the slip limit; NaN unless both digits touch) [-]",
}
