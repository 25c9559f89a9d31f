"""What a trial reads its guard signals from (:class:`Perception`).

Three kinds: the declared oracle (:class:`~isot_cli.perception.ground_truth.GroundTruthPerception`,
``perception.mode: ground_truth``), the paper's pipelines (:class:`~isot_cli.perception.pipeline.PipelinePerception`,
``perception.mode: pipeline``, HRC) and a person's own perception (:class:`~isot_cli.perception.human.HumanPerception`,
HHC). Each keeps the ground-truth instrument at hand (``truth``): the trial log's contact forces and gestures, and
what the leader feels of the follower's grasp, come from it whatever the follower perceives through.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import mujoco
import numpy as np

if TYPE_CHECKING:
    from isot_cli.perception.contacts import PadContact
    from isot_cli.perception.ground_truth import GroundTruthPerception


@runtime_checkable
class Perception(Protocol):
    """The guard signals of a trial, read at the signal rate (100 Hz) by :func:`~isot_cli.trial.collab.run_trial`."""

    @property
    def truth(self) -> GroundTruthPerception:
        """The ground-truth instrument (the oracle itself in ``ground_truth`` mode)."""

    @property
    def last_contacts(self) -> Sequence[PadContact] | None:
        """The instrument's pad contacts at the last :meth:`signals` (logged), None before it."""

    @property
    def seconds(self) -> Mapping[str, float]:
        """Wall time spent in each pipeline stage so far [s]; empty without pipelines."""

    def signals(self, data: mujoco.MjData, state: str) -> dict[str, float]:
        """Every signal of :data:`~isot_cli.signals.SIGNALS` (and, for a person, ``HUMAN_SIGNALS``) but the
        follower's own (``at_target``, ``grasp_failed``), with the state machine in ``state``."""

    def tracked_wrist(self) -> np.ndarray:
        """The leader's wrist as the tracking pipeline estimates it, base frame [m]; NaN without tracking."""

    def log_arrays(self) -> dict[str, np.ndarray]:
        """What the perception adds to the trial log at the trial's end (docs/logs.md); empty for most."""

    def close(self) -> None:
        """Release what the perception holds (renderers); the trial calls it once at its end."""
