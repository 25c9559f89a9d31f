"""The paper's qualitative claims (Section V) checked on the 95 % intervals of two summaries, HRC and HHC, of one
task. Rules: ``docs/metrics.md``, "Findings"."""

from __future__ import annotations

from collections.abc import Mapping
from typing import NamedTuple

from isot_cli.metrics.statistics import ordered_verdict, similar_verdict

#: "Similar": both intervals overlap and their union lies within this fraction of its midpoint.
SIMILAR_MARGIN = 0.10


class Claim(NamedTuple):
    text: str
    keys: tuple[str, ...]  #: summary keys, each with ``<key>_ci95``
    relation: str  #: HRC "below" / "above" HHC, or "similar"


CLAIMS = (
    Claim("HRC below HHC in grasp correction", ("grasp_correction_mm",), "below"),
    Claim("HRC below HHC in cumulative posture deviation", ("posture_deviation_pct",), "below"),
    Claim("HRC above HHC in task repeatability", ("repeatability_C",), "above"),
    Claim("HRC latency above HHC", ("latency_s",), "above"),
    Claim("Approach adaptation similar (Δr and Δθ)", ("approach_dr_mean_m", "approach_dtheta_mean_rad"), "similar"),
)


def verdict(claim: Claim, hrc: Mapping, hhc: Mapping) -> str:
    """``yes``, ``no`` or ``inconclusive``: per key from the interval overlap; ``no`` if any key says no, ``yes`` if
    all say yes."""
    verdicts = [
        similar_verdict(hrc.get(key + "_ci95"), hhc.get(key + "_ci95"), SIMILAR_MARGIN)
        if claim.relation == "similar"
        else ordered_verdict(hrc.get(key + "_ci95"), hhc.get(key + "_ci95"), claim.relation)
        for key in claim.keys
    ]
    if "no" in verdicts:
        return "no"
    return "yes" if all(v == "yes" for v in verdicts) else "inconclusive"
