r"""The follower's wrist as the paper's measurement chain reads it: ``metrics.source: tracker``.

The paper computes its metrics "from the data that is collected using the same skeleton tracking algorithm". With
``source: tracker`` the wrist-based Table I values (approach, latency and motion, posture deviation, C) read the
follower's wrist through the task's tracking chain (:class:`~isot_cli.config.experiment.TrackingSpec`) instead of
the simulator's truth, for both followers alike:

1. a frame every :math:`1/\text{rate}` [s]: the true wrist at the capture time, in the tracking camera's optical
   frame, projected to its pixel plus ``pixel_noise`` [px], its depth plus ``depth_noise`` [m];
2. Eq. 40 deprojects it and Eq. 41 maps it to the base frame;
3. the first-order low-pass at ``cutoff`` [Hz], each estimate time-stamped ``delay`` [s] after its capture (when
   a logger receives it), linearly interpolated between frames onto the log's times (as an analysis of the
   recorded frames would); before the first frame, its estimate.

What it leaves out, and says so in docs/metrics.md: occlusion of the follower's wrist and the keypoint detector's
errors (the depth is the wrist centre's, not a rendered surface's). The noise of each trial is drawn from its own
stream (:func:`chain_seed`), so a run's metrics are the same bytes whenever they are computed.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Literal, NamedTuple

import mujoco
import numpy as np

from isot_cli import constants as C
from isot_cli.metrics.statistics import seed_of
from isot_cli.perception.camera import (
    CameraPose,
    Intrinsics,
    camera_pose,
    deproject,
    intrinsics,
    project,
    to_base,
    to_camera,
)

#: Where the wrist of the metrics comes from: the simulator, or the paper's tracking chain.
Source = Literal["truth", "tracker"]
SOURCES: tuple[Source, ...] = ("truth", "tracker")


class TrackingChain(NamedTuple):
    """The tracking camera and the tracking parameters the chain reads the wrist with."""

    pose: CameraPose  #: the fixed tracking camera's optical frame in the base frame
    intrinsics: Intrinsics
    rate: float  #: [Hz]
    delay: float  #: [s]
    pixel_noise: float  #: SD [px]
    depth_noise: float  #: SD [m]
    cutoff: float  #: low-pass cutoff [Hz]


class MeasurementChain(NamedTuple):
    """What :func:`~isot_cli.metrics.run.run_metrics` needs to read a run's wrists through the tracker."""

    source: Source  #: the source of the Table I values; the other one is reported beside them
    tracking: TrackingChain
    seed: int  #: the run's seed


def camera_entry(model: mujoco.MjModel) -> dict:
    """``manifest.json``'s ``tracking_camera``: the fixed tracking camera's optical frame and intrinsics."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)  # camera poses are computed by mj_camlight, part of the position stage
    camera = model.cam(C.TRACKING_CAMERA).id
    pose = camera_pose(data, camera)
    return {
        "rotation": pose.rotation.tolist(),
        "translation": pose.translation.tolist(),
        "intrinsics": intrinsics(model, camera)._asdict(),
    }


def chain_from_manifest(manifest: Mapping) -> MeasurementChain | None:
    """The measurement chain of a run from its manifest (its task's ``metrics.source`` and ``perception.tracking``,
    the recorded ``tracking_camera`` and the seed); None for a run recorded without the camera."""
    camera = manifest.get("tracking_camera")
    if camera is None:
        return None
    config = manifest["config"]
    tracking = config["perception"]["tracking"]
    chain = TrackingChain(
        CameraPose(np.asarray(camera["rotation"], float), np.asarray(camera["translation"], float)),
        Intrinsics(**camera["intrinsics"]),
        *(float(tracking[key]) for key in ("rate", "delay", "pixel_noise", "depth_noise", "cutoff")),
    )
    return MeasurementChain(config.get("metrics", {}).get("source", "truth"), chain, int(manifest["seed"]))


def chain_seed(run_seed: int, index: int) -> int:
    """The seed of trial ``index``'s tracking noise: its own stream, apart from the trial's simulation."""
    return seed_of(f"metrics.source=tracker/{run_seed}/{index}")


def tracked_wrist(t: np.ndarray, wrist: np.ndarray, chain: TrackingChain, rng: np.random.Generator) -> np.ndarray:
    """The wrist (N, 3) [m] at the log times ``t`` (N,) [s] as the tracking chain reports it (module docstring)."""
    period = 1.0 / chain.rate
    captures = np.arange(0.0, float(t[-1]) + 1e-9, period)
    truth = np.column_stack([np.interp(captures, t, wrist[:, axis]) for axis in range(3)])
    optical = to_camera(chain.pose, truth)
    pixels = project(chain.intrinsics, optical) + rng.normal(0.0, chain.pixel_noise, (len(captures), 2))
    depth = optical[:, 2] + rng.normal(0.0, chain.depth_noise, len(captures))
    measured = to_base(chain.pose, deproject(chain.intrinsics, pixels, depth))
    alpha = 1.0 - math.exp(-2.0 * math.pi * chain.cutoff * period)
    filtered = np.empty_like(measured)
    filtered[0] = measured[0]
    for k in range(1, len(measured)):
        filtered[k] = filtered[k - 1] + alpha * (measured[k] - filtered[k - 1])
    readable = captures + chain.delay
    return np.column_stack([np.interp(t, readable, filtered[:, axis]) for axis in range(3)])


def with_source(log: Mapping[str, np.ndarray], chain: MeasurementChain, index: int) -> dict[str, np.ndarray]:
    """``log`` with its ``wrist`` read through the tracking chain (trial ``index``'s noise stream)."""
    rng = np.random.default_rng(chain_seed(chain.seed, index))
    wrist = tracked_wrist(np.asarray(log["t"]), np.asarray(log["wrist"]), chain.tracking, rng)
    return {**log, "wrist": wrist}
