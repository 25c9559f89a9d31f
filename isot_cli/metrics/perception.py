"""Perception accuracy from trial logs: the pipelines' estimates against the simulator's truth, both logged."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

Log = Mapping[str, np.ndarray]


def _error_mm(log: Log, estimate: str, truth: str) -> float | None:
    """Median distance [mm] between an estimate and the truth over the samples where the estimate exists."""
    if estimate not in log or truth not in log or len(log[estimate]) == 0:
        return None
    a, b = np.asarray(log[estimate], dtype=float), np.asarray(log[truth], dtype=float)
    finite = np.all(np.isfinite(a), axis=1)
    if not finite.any():
        return None
    return 1000.0 * float(np.median(np.linalg.norm(a[finite] - b[finite], axis=1)))


def perception_metrics(log: Log) -> dict:
    """``wrist_tracking_error_mm``: the tracked active wrist against the leader's wrist site; and
    ``object_localization_error_mm``: the published grasp point against the grasp site (while one is published)."""
    return {
        "wrist_tracking_error_mm": _error_mm(log, "tracked_wrist", "leader_wrist"),
        "object_localization_error_mm": _error_mm(log, "object_estimate", "grasp_site"),
    }


def summarize_perception(trials: Sequence[dict]) -> dict:
    out = {}
    for key in ("wrist_tracking_error_mm", "object_localization_error_mm"):
        values = [t[key] for t in trials if t.get(key) is not None]
        out[key] = float(np.mean(values)) if values else None
    return out
