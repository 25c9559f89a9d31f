"""Confidence intervals and interval comparisons for Table I (``docs/metrics.md``, "Statistics").

Wilson score interval for proportions, seeded percentile bootstrap over trials for everything else; both
deterministic, so the same trials give the same bytes.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np

#: Bootstrap resamples per interval.
RESAMPLES = 2000
#: Coverage of every interval.
CONFIDENCE = 0.95


class Interval(NamedTuple):
    lo: float
    hi: float


def seed_of(name: str) -> int:
    """A fixed bootstrap seed derived from a name (e.g. the metric's key), the same in every process."""
    return zlib.crc32(name.encode())


def wilson_interval(successes: int, n: int, z: float = 1.96) -> Interval | None:
    """Wilson score interval of a proportion ``successes / n`` (``z``: the normal quantile of the coverage, 1.96 for
    95 %); None without trials."""
    if n <= 0:
        return None
    p = successes / n
    denominator = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denominator
    half = z * math.sqrt(p * (1.0 - p) / n + z * z / (4 * n * n)) / denominator
    return Interval(max(0.0, centre - half), min(1.0, centre + half))


def bootstrap_interval(
    values: Sequence,
    statistic: Callable[[np.ndarray], float | None] | None = None,
    *,
    seed: int | str,
    resamples: int = RESAMPLES,
    confidence: float = CONFIDENCE,
) -> Interval | None:
    """Percentile bootstrap interval of ``statistic`` (default: the mean) over ``resamples`` resamples of
    ``values`` with replacement, drawn by ``numpy.random.default_rng(seed)`` (a string seed goes through
    :func:`seed_of`). For a set-level statistic pass the trial indices as ``values`` and a ``statistic`` of the
    resampled indices; a resample it returns None (or NaN) for is left out. None with fewer than two values or
    when no resample is defined."""
    array = np.asarray(values)
    if len(array) < 2:
        return None
    rng = np.random.default_rng(seed_of(seed) if isinstance(seed, str) else seed)
    draws = array[rng.integers(0, len(array), size=(resamples, len(array)))]
    if statistic is None:
        stats = draws.mean(axis=1)
    else:
        stats = np.array([np.nan if (s := statistic(d)) is None else s for d in draws], dtype=float)
        stats = stats[np.isfinite(stats)]
    if len(stats) == 0:
        return None
    tail = 50.0 * (1.0 - confidence)
    lo, hi = np.percentile(stats, [tail, 100.0 - tail])
    return Interval(float(lo), float(hi))


def ordered_verdict(a: Sequence[float] | None, b: Sequence[float] | None, relation: str) -> str:
    """Whether the claim "a is below (above) b" is reproduced by two intervals: ``yes`` when they are disjoint in
    the claimed direction, ``no`` when disjoint in the other, ``inconclusive`` when they overlap or one is
    missing."""
    if a is None or b is None:
        return "inconclusive"
    if relation == "above":
        a, b = b, a
    if a[1] < b[0]:
        return "yes"
    return "no" if a[0] > b[1] else "inconclusive"


def similar_verdict(a: Sequence[float] | None, b: Sequence[float] | None, margin: float) -> str:
    """Whether "a is similar to b" is reproduced: ``no`` when the intervals are disjoint, ``yes`` when they overlap
    and their union lies within ±``margin`` (a fraction) of its midpoint, ``inconclusive`` otherwise (too wide to
    tell, or an interval is missing)."""
    if a is None or b is None:
        return "inconclusive"
    lo, hi = min(a[0], b[0]), max(a[1], b[1])
    if a[1] < b[0] or b[1] < a[0]:
        return "no"
    return "yes" if hi - lo <= margin * abs(hi + lo) else "inconclusive"
