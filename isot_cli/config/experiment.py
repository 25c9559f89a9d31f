"""Schema of a task file (``tasks/<task>.yaml``): objects, leader script, switching states and guarded transitions.
The friction coefficient of the friction-cone criterion is the threshold of the ``slip_ratio`` guards (0.75).

One concern, the task file, in one module: its sections (perception, object, leader, human follower, states,
metrics) are models of that one file, and the protocols that name task files (HHC/HRC, fusion, robots) follow it."""

from __future__ import annotations

from typing import Annotated, ClassVar, Literal

from pydantic import Field, model_validator

from isot_cli import constants as C
from isot_cli.config.sensing import SensorErrors
from isot_cli.config.source import did_you_mean
from isot_cli.config.validation import FileModel, StrictModel
from isot_cli.signals import HUMAN_SIGNALS, SIGNALS

StateKind = Literal["home", "pregrasp", "grasp", "manipulate", "release"]


class PoseVariation(StrictModel):
    """Per-trial uniform variation of the object's start pose around the scene's."""

    x: float = Field(0.03, ge=0, description="half-range along base x [m]")
    y: float = Field(0.03, ge=0, description="half-range along base y [m]")
    yaw: float = Field(0.3, ge=0, description="half-range of the rotation about the vertical [rad]")


class ObjectSpec(StrictModel):
    body: str = Field(description="free body the leader holds (scene name)")
    grasp_body: str = Field(description="body the follower grips")
    grasp_site: str = Field(description="site at the follower's grasp point")
    base_site: str = Field(description="site where the leader grips")
    width: float = Field(gt=0, le=0.08, description="object width across the follower's fingers [m]")
    pose_variation: PoseVariation = PoseVariation()


class ScrewAction(StrictModel):
    """Turn the held object about its axis (finger twist) against the follower's grip."""

    type: Literal["screw"]
    turns: float = Field(2.0, gt=0, description="turns to drive [rev]")
    speed: float = Field(6.0, gt=0, description="finger twist speed [rad/s] (about one turn per second)")
    torque: float = Field(0.3, gt=0, description="maximum twisting torque of the fingers [N m]")


class PullAction(StrictModel):
    """Pull the held object away from the part the follower grips, along the object's axis."""

    type: Literal["pull"]
    distance: float = Field(0.05, gt=0, description="hand travel [m]")
    duration: float = Field(1.0, gt=0, description="minimum-jerk duration of the pull [s]")


class Variability(StrictModel):
    """Trial-to-trial variability of the leader (same draw for trial k of every condition)."""

    timing_sd: float = Field(0.1, ge=0, description="SD of every phase duration [s]")
    position_sd: float = Field(0.01, ge=0, description="SD of the hold-up hand position [m]")


class LeaderSpec(StrictModel):
    """The leader's script (paper Section V): grip at the base, hold up, wait for the follower's grasp, act, show
    an open palm, return home. Every motion is minimum-jerk (Flash & Hogan 1985)."""

    arm: Literal["right", "left"] = "right"
    start_delay: float = Field(0.5, ge=0, description="[s]")
    reach_time: float = Field(1.2, gt=0, description="reach to the object's base [s]")
    lift_time: float = Field(1.0, gt=0, description="lift it to the hold-up pose [s]")
    hold_height: float = Field(0.12, gt=0, description="object base above the table while held up [m]")
    hold_offset: tuple[float, float] = Field(
        (-0.05, 0.0), description="hold-up position relative to the object's start, towards the leader (x, y) [m]"
    )
    action: Annotated[ScrewAction | PullAction, Field(discriminator="type")]
    action_delay: float = Field(0.5, ge=0, description="pause after the follower's lift before acting [s]")
    palm_move_time: float = Field(0.8, gt=0, description="raise the hand to the open-palm pose [s]")
    palm_time: float = Field(1.0, gt=0, description="duration of the open-palm gesture [s]")
    home_time: float = Field(1.2, gt=0, description="return to the initial posture [s]")
    variability: Variability = Variability()

    @property
    def side(self) -> str:
        """The active arm's letter in the human model's names: ``r`` or ``l``."""
        return "r" if self.arm == "right" else "l"


class StateSpec(StrictModel):
    """A switching state: its role in Algorithm 1 and the stack it runs."""

    kind: StateKind
    stack: str = Field(description="stack file name in stacks/ (without .yaml)")
    height_factor: float = Field(4.0, gt=0, description="pregrasp: hand above the leader's wrist at factor x |Z_w|")
    lift_factor: float = Field(2.0, gt=0, description="manipulate: lift the object to factor x |Z_w|")
    approach_height: float = Field(0.06, gt=0, description="grasp: descend from this height above the grasp [m]")
    squeeze: float = Field(
        0.004,
        ge=0,
        description="grasp: commanded finger opening below the object's half "
        "width, sets the grip force with the gripper's stiffness [m]",
    )
    move_time: float = Field(1.5, gt=0, description="minimum-jerk duration of the state's hand motion [s]")
    retries: int = Field(
        3,
        ge=0,
        description="grasp: grasps of a freshly localized object after the first one "
        "(each failure sends the follower back to re-localize), and "
        "pregrasp: withdrawals without finding the object, before the "
        "follower gives up and the trial fails with the cause [-]",
    )


class Guard(StrictModel):
    known: ClassVar[dict[str, str]] = SIGNALS  #: the signals a guard may name
    signal: str
    above: float | None = None
    below: float | None = None
    for_: float = Field(0.0, alias="for", ge=0, description="dwell time the condition must hold [s]")

    model_config = StrictModel.model_config | {"populate_by_name": True}

    @model_validator(mode="after")
    def _check(self) -> Guard:
        if self.signal not in self.known:
            raise ValueError(
                f"unknown signal {self.signal!r}{did_you_mean(self.signal, self.known)} "
                f"(valid: {', '.join(self.known)})"
            )
        if (self.above is None) == (self.below is None):
            raise ValueError("give exactly one of 'above' and 'below'")
        return self


class TransitionSpec(StrictModel):
    from_: str = Field(alias="from")
    to: str
    when: list[Guard] = Field(min_length=1, description="all guards must hold")
    cause: str = Field("", description="label recorded with the transition")

    model_config = StrictModel.model_config | {"populate_by_name": True}


class HumanGuard(Guard):
    """A guard of the human follower's own rules: it may also name the signals only a person feels."""

    known: ClassVar[dict[str, str]] = SIGNALS | HUMAN_SIGNALS


class HumanTransitionSpec(TransitionSpec):
    # a pydantic field narrowed in a subclass (validated as such); Sequence would change the message users see
    when: list[HumanGuard] = Field(  # type: ignore[assignment]
        min_length=1, description="all guards must hold"
    )


class ExGaussian(StrictModel):
    """x = N(mu, sigma^2) + Exp(tau), the reaction-time distribution of Hohle (1965) and Luce (1986); mean mu + tau,
    variance sigma^2 + tau^2."""

    type: Literal["ex_gaussian"]
    mu: float = Field(gt=0, description="mean of the Gaussian component [s]")
    sigma: float = Field(ge=0, description="SD of the Gaussian component [s]")
    tau: float = Field(ge=0, description="mean of the exponential component [s]")


class LogNormal(StrictModel):
    """x = median exp(N(0, sigma_log^2)); mean median exp(sigma_log^2 / 2)."""

    type: Literal["lognormal"]
    median: float = Field(gt=0, description="median [s]")
    sigma_log: float = Field(ge=0, description="SD of ln x [-]")


Latency = Annotated[ExGaussian | LogNormal, Field(discriminator="type")]


class HumanPerceptionSpec(StrictModel):
    """What the human follower perceives (``perception/human.py``): the scene seen late and noisy, its own pinch felt
    late. Every seen signal is the state ``visual_delay`` ago, every felt one the state ``tactile_delay`` ago."""

    visual_delay: float = Field(0.11, ge=0, le=0.5, description="visual feedback delay [s]")
    position_noise: float = Field(
        0.005, ge=0, description="SD per axis of the seen object and leader wrist positions, drawn per fixation [m]"
    )
    axis_noise: float = Field(
        0.05, ge=0, description="SD of the seen object axis' tilt per tangent direction, drawn per fixation [rad]"
    )
    tactile_delay: float = Field(
        0.074, ge=0, le=0.5, description="delay of the felt contact, load and slip: the grip's reflex loop [s]"
    )


class HumanFollowerSpec(StrictModel):
    """The human follower of the human-human condition (paper Section V instructions), its non-dominant arm
    (``docs/human_follower.md``). Literature values or declared assumptions, none fitted to the paper's Table I;
    sources in the bundled task files."""

    reaction_time: Latency = Field(
        ExGaussian(type="ex_gaussian", mu=0.18, sigma=0.02, tau=0.05),
        description="visual reaction time, seen cue -> onset of the response (visual_delay "
        "included), drawn per response [s]",
    )
    contact_latency: Latency = Field(
        ExGaussian(type="ex_gaussian", mu=0.15, sigma=0.015, tau=0.03),
        description="felt secure contact -> onset of the lift (tactile_delay included), drawn per grasp [s]",
    )
    fitts_a: float = Field(0.1, ge=0, description="Fitts' law intercept, MT = a + b log2(D / W + 1) [s]")
    fitts_b: float = Field(0.1, ge=0, description="Fitts' law slope [s/bit]")
    target_width: float = Field(0.02, gt=0, description="W of Fitts' law: the width of the grasped part [m]")
    movement_time_cv: float = Field(
        0.1, ge=0, description="scatter of each movement's duration around Fitts' law: MT exp(N(0, cv^2)) [-]"
    )
    endpoint_noise: float = Field(
        0.03, ge=0, description="SD of the endpoint error per metre moved (signal-dependent noise) [-]"
    )
    grasp_noise: float = Field(
        0.004, ge=0, description="SD of the pinch placement along the object's axis, drawn per grasp [m]"
    )
    grip_baseline: float = Field(2.0, gt=0, description="grip force per digit with no load [N]")
    grip_safety_margin: float = Field(
        1.4,
        ge=1,
        description="gain of the grip-load coupling, grip = baseline + "
        "margin x slip force, slip force = load / (2 mu) [-]",
    )
    max_grip: float = Field(20.0, gt=0, description="strongest pinch force per digit [N]")
    perception: HumanPerceptionSpec = HumanPerceptionSpec()
    transitions: list[HumanTransitionSpec] | None = Field(
        None,
        description="the human's own decision rules, used "
        "under HHC (schema of transitions; guards may also name "
        "HUMAN_SIGNALS); not given: the task's transitions",
    )


ActiveStates = Literal["all"] | list[str]


class TrackingSpec(StrictModel):
    """The tracking camera's skeleton tracking (paper III-B): ``camprojection`` pixels of the 18 keypoints and the
    rendered depth at each pixel, deprojected (Eq. 40) into the robot base frame (Eq. 41)."""

    rate: float = Field(5.0, gt=0, le=100, description="frame rate: the sensors' interval is 1 / rate [Hz]")
    delay: float = Field(0.1, ge=0, le=1, description="processing latency: the camprojection sensors' delay [s]")
    pixel_noise: float = Field(
        0.5, ge=0, description="realism ideal: SD of the keypoint pixel coordinates (lab: errors.keypoints) [px]"
    )
    depth_noise: float = Field(
        0.004, ge=0, description="realism ideal: SD of the depth reading (lab: errors.depth.tracking) [m]"
    )
    depth_window: int = Field(
        2, ge=0, le=10, description="depth at a keypoint: median over this many pixels around it [px]"
    )
    surface_offset: float = Field(
        0.035, ge=0, description="a joint centre lies this far behind the visible surface (limb radius) [m]"
    )
    depth_band: tuple[float, float] = Field(
        (0.3, 3.0), description="band-pass on depth: keypoints whose depth is outside [near, far] are rejected [m]"
    )
    cutoff: float = Field(
        2.0, gt=0, description="the keypoints' low-pass at rest (the One Euro filter's minimum cutoff) [Hz]"
    )
    speed_gain: float = Field(
        0.0, ge=0, description="the One Euro filter's cutoff grows by this per m/s of keypoint speed [Hz s/m]"
    )
    speed_cutoff: float = Field(1.0, gt=0, description="the One Euro filter's low-pass on the speed [Hz]")
    calibration_frames: int = Field(
        3, ge=1, description="the bone lengths are the median of this many first frames (the leader at home) [-]"
    )
    median_frames: int = Field(
        3, ge=1, description="each keypoint: median of its last this many accepted measurements, then the low-pass [-]"
    )
    depth_gate: float = Field(
        0.15, gt=0, description="a keypoint's depth: its window's depths within this of the predicted one [m]"
    )
    bone_tolerance: float = Field(
        0.3,
        gt=0,
        description="a keypoint whose bone to its parent differs from the "
        "calibrated length by more than this share is occluded [-]",
    )
    max_bone: float = Field(
        0.7,
        gt=0,
        description="calibration: a keypoint farther than this from its parent is a detector error, not a bone; "
        "the longest COCO-18 bone, neck to hip, is about 0.55 m for a 1.9 m adult (Winter 2009) [m]",
    )
    duplicate_radius: float = Field(
        0.0,
        ge=0,
        description="a left/right pair of limb keypoints measured closer than this is one detection reported twice "
        "(an inversion): neither is used (0: no check) [m]",
    )
    reacquire_frames: int = Field(
        0,
        ge=0,
        description="a keypoint the bone check rejects this many frames in a row, with measurements that agree "
        "within reacquire_radius, is re-acquired and its bone re-calibrated (0: never) [-]",
    )
    reacquire_radius: float = Field(
        0.05, gt=0, description="re-acquisition: the rejected measurements' largest distance to their median [m]"
    )
    hold_rise: float = Field(0.15, gt=0, description="holding up: wrist raised this much above its home [m]")
    palm_above_shoulder: float = Field(
        -0.15, description="open palm: wrist higher than this above the shoulder (negative: below it) [m]"
    )
    home_radius: float = Field(0.04, gt=0, description="at home: wrist within this of its calibrated home [m]")
    hysteresis: float = Field(
        0.0, ge=0, description="a gesture seen holds until its threshold is passed by this the other way [m]"
    )
    active: ActiveStates = Field("all", description="states that run the pipeline ('all' or a list)")


class DetectorSettings(StrictModel):
    """The detection pipeline's parameters (paper III-C; ``docs/detection.md``). Those that change the features
    (FEATURE_FIELDS in ``perception/detection.py``) must equal the shipped dataset's, or retrain."""

    crop_min: tuple[float, float, float] = Field(
        (-0.2, -0.6, 0.01), description="workspace box, base frame, lower corner [m]"
    )
    crop_max: tuple[float, float, float] = Field((0.9, 0.9, 0.8), description="workspace box, upper corner [m]")
    max_depth: float = Field(1.0, gt=0, description="farthest depth kept [m]")
    focus_radius: float = Field(0.2, gt=0, description="with a focus point, points farther from it are dropped [m]")
    voxel_size: float = Field(0.003, gt=0, description="voxel down-sampling edge [m]")
    outlier_neighbors: int = Field(8, ge=1, description="statistical outlier removal: neighbours [-]")
    outlier_std_ratio: float = Field(3.0, gt=0, description="statistical outlier removal: SD ratio [-]")
    plane_distance: float = Field(0.005, gt=0, description="RANSAC inlier distance to the plane [m]")
    ransac_n: int = Field(3, ge=3, description="points per RANSAC hypothesis [-]")
    ransac_iterations: int = Field(60, ge=1, description="RANSAC hypotheses [-]")
    plane_min_share: float = Field(
        0.2, gt=0, le=1, description="remove the plane only if it holds this share of the points [-]"
    )
    plane_min_size: float = Field(0.3, gt=0, description="... and its inliers span at least this diagonal [m]")
    cluster_eps: float = Field(0.009, gt=0, description="Eq. 10 xi: DBSCAN neighbourhood radius [m]")
    cluster_min_points: int = Field(4, ge=1, description="Eq. 10 MinPts, the point itself included [-]")
    min_cluster_points: int = Field(15, ge=1, description="smaller clusters are dropped [-]")
    max_cluster_points: int = Field(4000, ge=1, description="larger clusters are dropped (background) [-]")
    max_cluster_size: float = Field(
        0.4, gt=0, description="clusters with a larger bounding-box diagonal are dropped [m]"
    )
    normal_radius: float = Field(0.01, gt=0, description="normal estimation radius (FPFH) [m]")
    fpfh_radius: float = Field(0.02, gt=0, description="FPFH feature radius [m]")
    seed: int = Field(0, ge=0, description="RANSAC random seed [-]")


class DetectionSpec(DetectorSettings):
    """The eye-in-hand detection camera (paper III-C): depth render -> point cloud -> crop, voxel grid, outlier
    removal, RANSAC plane, Euclidean clustering (Eq. 10) -> SVM class -> grasp point (Eq. 11)."""

    rate: float = Field(25.0, gt=0, le=100, description="frame rate [Hz]")
    delay: float = Field(0.04, ge=0, le=1, description="processing latency from capture to signal [s]")
    depth_noise: float = Field(
        0.001, ge=0, description="realism ideal: SD of the depth reading (lab: errors.depth.detection) [m]"
    )
    object_class: str | None = Field(
        None,
        description="the detector class of the task object (required in "
        "pipeline mode; docs/detection.md lists the classes)",
    )
    window: int = Field(6, ge=1, description="the published grasp point is the median of this many sightings [-]")
    hold: float = Field(0.2, ge=0, description="a sighting persists this long through frames that miss the object [s]")
    min_score: float = Field(0.3, ge=0, le=1, description="a detection of the class counts from this probability [-]")
    focus_on_wrist: bool = Field(True, description="keep only points within focus_radius of the tracked wrist")
    method: Literal["full", "tracked"] = Field(
        "full",
        description="full: every frame searches the wrist's focus ball and classifies every cluster; tracked: "
        "after a sighting the frame before confirms (within track_gate), frames search track_radius around it and "
        "classify only the clusters no detection of the last frame matches, with a full frame every "
        "reclassify_frames",
    )
    track_radius: float = Field(0.12, gt=0, description="tracked: the search ball around the last sighting [m]")
    track_gate: float = Field(
        0.025,
        ge=0,
        description="tracked: a cluster within this of a last frame's detection keeps its class, and a sighting "
        "within this of the frame before's is confirmed [m]",
    )
    reclassify_frames: int = Field(5, ge=1, description="tracked: every this many frames is a full frame [-]")
    axis_prior: tuple[float, float, float] = Field(
        (0.0, 0.0, 1.0), description="where the axis estimate starts from: the object's axis as it is held (up) [-]"
    )
    axis_face_angle: float = Field(
        20.0,
        gt=0,
        lt=45,
        description="a surface normal within this of the axis "
        "belongs to an end face, within this of orthogonal to a side [deg]",
    )
    active: ActiveStates = Field("all", description="states that run the pipeline")


class TactileSpec(StrictModel):
    """The finger-pad tactile sensors (paper III-D): 2 x 16 taxels -> spline surface and deformation ->
    f = Neural(D_x, D_y, D_z) -> Eq. 12 -> friction cone."""

    delay: float = Field(0.001, ge=0, le=0.1, description="sensor delay (MuJoCo sensor delay) [s]")
    cone: Literal["coulomb", "paper"] = Field(
        "coulomb",
        description="friction-cone form of slip_ratio: |f_t| / f_n, or the paper's deformation ratio (docs/tactile.md)",
    )
    contact_force: float = Field(0.3, gt=0, description="a pad is in contact above this estimated normal force [N]")
    active: ActiveStates = Field("all", description="states that run the pipeline")


class PerceptionSpec(StrictModel):
    """Where the guard signals come from: the three pipelines, or the declared ground-truth oracle."""

    mode: Literal["pipeline", "ground_truth"] = Field(
        "pipeline",
        description="pipeline (the paper's cameras and tactile sensors) or ground_truth (oracle: simulator state)",
    )
    realism: Literal["lab", "ideal"] = Field(
        "ideal",
        description="lab: the sensors' error models (perception.errors, docs/sensing.md); ideal (the ablation): "
        "Gaussian pixel and depth noise only, exact tactile readings, perfect calibration",
    )
    errors: SensorErrors = SensorErrors()
    tracking: TrackingSpec = TrackingSpec()
    detection: DetectionSpec = DetectionSpec()
    tactile: TactileSpec = TactileSpec()
    actuator_delay: float = Field(
        0.001, ge=0, le=0.1, description="action loop latency: the arm and gripper actuators' delay [s]"
    )


class LogSpec(StrictModel):
    """What the trial log keeps besides its 100 Hz series (docs/logs.md)."""

    replay_rate: float = Field(
        30.0,
        gt=0,
        le=1000,
        description="rate of the replay log, the whole scene's joint positions (replay_t, replay_qpos) [Hz]",
    )


class MetricsSpec(StrictModel):
    """Where the Table I values read the follower's wrist from (docs/metrics.md, "Where the data comes from")."""

    source: Literal["truth", "tracker"] = Field(
        "truth",
        description="truth: the simulator's wrist; tracker: the wrist through the task's skeleton-tracking chain "
        "(the paper's measurement); the other source is reported beside it",
    )


class TaskFile(FileModel):
    name: str
    label: str = ""
    scene: str
    robot: str = Field(
        C.DEFAULT_ROBOT,
        description="the follower robot: a bundled robot's name (robots/<name>/robot.yaml) or the path of a robot file",
    )
    perception: PerceptionSpec = PerceptionSpec()
    object: ObjectSpec
    leader: LeaderSpec
    human_follower: HumanFollowerSpec = HumanFollowerSpec()
    states: dict[str, StateSpec]
    initial: str = "home"
    transitions: list[TransitionSpec] = Field(min_length=1)
    timeout: float = Field(40.0, gt=0, description="a trial fails when it has not ended by then [s]")
    log: LogSpec = LogSpec()
    metrics: MetricsSpec = MetricsSpec()

    @property
    def kinds(self) -> dict[str, StateKind]:
        """Each state's kind by its name: what the followers, the trial's events and the metrics go by."""
        return {name: state.kind for name, state in self.states.items()}

    @model_validator(mode="after")
    def _check_machine(self) -> TaskFile:
        names = list(self.states)
        machines: dict[str, list[TransitionSpec] | list[HumanTransitionSpec]] = {"transitions": self.transitions}
        if self.human_follower.transitions is not None:
            machines["human_follower.transitions"] = self.human_follower.transitions
        problems = []
        if self.initial not in self.states:
            problems.append(f"initial state {self.initial!r} is not declared{did_you_mean(self.initial, names)}")
        for key, transitions in machines.items():
            for i, t in enumerate(transitions):
                for end in (t.from_, t.to):
                    if end not in self.states:
                        problems.append(
                            f"{key}[{i}]: unknown state {end!r}{did_you_mean(end, names)} (valid: {', '.join(names)})"
                        )
        for pipeline in ("tracking", "detection", "tactile"):
            active = getattr(self.perception, pipeline).active
            for state in [] if active == "all" else active:
                if state not in self.states:
                    problems.append(
                        f"perception.{pipeline}.active: unknown state {state!r}"
                        f"{did_you_mean(state, names)} (valid: {', '.join(names)})"
                    )
        if problems:
            raise ValueError("; ".join(problems))
        for key, transitions in machines.items():
            prefix = "" if key == "transitions" else f"{key}: "
            reachable, frontier = {self.initial}, [self.initial]
            while frontier:
                state = frontier.pop()
                for t in transitions:
                    if t.from_ == state and t.to not in reachable:
                        reachable.add(t.to)
                        frontier.append(t.to)
            unreachable = [s for s in names if s not in reachable]
            stuck = [s for s in names if not any(t.from_ == s for t in transitions)]
            if unreachable:
                problems.append(f"{prefix}unreachable from {self.initial!r}: {', '.join(unreachable)}")
            if stuck:
                problems.append(f"{prefix}no transition out of: {', '.join(stuck)}")
        if problems:
            raise ValueError("; ".join(problems))
        return self


class ProtocolSpec(FileModel):
    """The comparative experiment (paper Section V): every task under every condition, trials paired by index."""

    name: str
    tasks: list[str] = Field(min_length=1, description="task files in tasks/ (without .yaml)")
    conditions: list[Literal["HHC", "HRC"]] = Field(["HHC", "HRC"], min_length=1)
    trials: int = Field(5, ge=1, description="trials per task and condition")
    seed: int = Field(0, ge=0, description="trial k of task t uses the seed (seed, t, k) in every condition")
    ablation: bool = Field(True, description="also run HRC with the ground-truth oracle (a pipeline ablation)")


ArmName = Annotated[str, Field(pattern=r"^[A-Za-z0-9_-]+$", description="the arm's label (a directory name)")]


class ArmSpec(StrictModel):
    """One arm of a comparison: the protocol's tasks under these overrides, HRC."""

    description: str = ""
    overrides: list[str] = Field([], description="dotted.key=value overrides of every task (as --set)")


class ArmsProtocolSpec(FileModel):
    """A comparison of arms: every task under every arm's overrides, HRC, trials paired by index (trial k of task t
    sees the same object pose and leader draw in every arm)."""

    name: str
    tasks: list[str] = Field(min_length=1, description="task files in tasks/ (without .yaml)")
    trials: int = Field(40, ge=1, description="trials per task and arm")
    seed: int = Field(0, ge=0, description="trial k of task t uses the seed (seed, t, k) in every arm")
    overrides: list[str] = Field([], description="dotted.key=value overrides of every task in every arm")

    @property
    def arm_overrides(self) -> dict[str, list[str]]:
        """Each arm's overrides of the tasks, after the protocol's."""
        raise NotImplementedError


class FusionProtocolSpec(ArmsProtocolSpec):
    """The fusion comparison (docs/fusion.md): the arms are the fusion topologies."""

    arms: dict[ArmName, ArmSpec] = Field(min_length=2, description="arm label -> its overrides")

    @property
    def arm_overrides(self) -> dict[str, list[str]]:
        return {arm: [*self.overrides, *spec.overrides] for arm, spec in self.arms.items()}  # as isot compare fusion


class RobotsProtocolSpec(ArmsProtocolSpec):
    """The robots comparison (docs/robots.md): the arms are robots, each a bundled robot's name (or a robot file's
    path) with the overrides it runs the tasks under (a 6-DoF arm's stacks, say)."""

    robots: dict[str, ArmSpec] = Field(min_length=1, description="robot -> its overrides")

    @property
    def arm_overrides(self) -> dict[str, list[str]]:
        return {robot: [*self.overrides, f"robot={robot}", *spec.overrides] for robot, spec in self.robots.items()}
