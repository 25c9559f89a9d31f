"""The metrics of one run directory from its saved trials, and its cell of ``table.json``: one function for both
``isot run`` / ``isot compare`` (while the trials are written) and ``isot metrics`` (from the files)."""

from __future__ import annotations

import collections
import json
import re
from collections.abc import Mapping, Sequence

import numpy as np

from isot_cli.metrics.measurement import SOURCES, MeasurementChain, with_source
from isot_cli.metrics.perception import perception_metrics, summarize_perception
from isot_cli.metrics.table1 import VALUES, WRIST_VALUES, Kinds, summarize, trial_metrics, wrist_path

#: The frame of the approach adaptation's azimuth, shared by both followers.
APPROACH_FRAME = "world axes (the Panda's base), shared by both followers"
#: The keys of a condition and task in ``table.json``.
TABLE_KEYS = ("trials", "failures", "approach_frame", "posture_repeatability_r") + tuple(
    f"{key}{suffix}" for key in VALUES for suffix in ("", "_n", "_ci95")
)


def run_metrics(
    trials: Sequence[tuple[dict, Mapping[str, np.ndarray]]],
    pipeline: bool,
    kinds: Kinds | None = None,
    chain: MeasurementChain | None = None,
) -> dict:
    """``metrics.json``'s content, ``{"summary", "trials"}``, from the trials' ``(trial_NNNN.json content, time
    series)`` (an empty time series for a trial that raised); the perception errors only for trials that perceived
    through the pipelines (the oracle's estimates are the truth). ``kinds``: the task's state kinds by name
    (:attr:`~isot_cli.config.experiment.TaskFile.kinds`; ``None``: each name is its kind). ``chain``: the run's
    measurement chain (:func:`~isot_cli.metrics.measurement.chain_from_manifest`): the Table I values come from its
    source, and the summary's ``wrist_by_source`` gives the wrist-based values from both sources; without one, from
    the truth alone."""
    ordered = sorted(trials, key=lambda trial: trial[0]["index"])
    sources = SOURCES if chain is not None else ("truth",)
    selected = chain.source if chain is not None else "truth"
    # the other source only gives the wrist-based values: no perception errors for it
    by_source = {
        source: _source_metrics(ordered, pipeline and source == selected, kinds, chain, source) for source in sources
    }
    rows, summary = by_source[selected]
    extra: dict = {"approach_frame": APPROACH_FRAME}
    if chain is not None:
        extra["metrics_source"] = chain.source
        extra["wrist_by_source"] = {
            source: {key + suffix: other[key + suffix] for key in WRIST_VALUES for suffix in ("", "_ci95")}
            for source, (_, other) in by_source.items()
        }
    return {
        "summary": summary
        | summarize_perception(rows)
        | extra
        | summarize_limits(rows)
        | {"failure_taxonomy": failure_taxonomy(rows)},
        "trials": rows,
    }


def _source_metrics(
    trials: Sequence[tuple[dict, Mapping[str, np.ndarray]]],
    pipeline: bool,
    kinds: Kinds | None,
    chain: MeasurementChain | None,
    source: str,
) -> tuple[list[dict], dict]:
    """The per-trial rows and the Table I summary with the wrist read from ``source``."""
    rows, paths = [], []
    for meta, log in trials:
        row = {
            "index": meta["index"],
            "success": meta["success"],
            "failure": meta["failure"],
            "failure_state": meta.get("failure_state"),
        }
        if meta.get("limits") is not None:
            row["limits"] = meta["limits"]
        if log:
            if source == "tracker" and chain is not None:
                log = with_source(log, chain, meta["index"])
            row |= trial_metrics(log, meta["events"], meta["transitions"], kinds)
            row |= perception_metrics(log) if pipeline else {}
            path = wrist_path(log, meta["events"]) if meta["success"] else None
            if path is not None:
                paths.append(path)
        rows.append(row)
    return rows, summarize(rows, paths)


#: (pattern of a trial's failure, its class in the taxonomy; groups fill the class's braces).
FAILURE_CLASSES = (
    (r"^timeout after [\d.]+ s in state '[^']*' \(leader: (\w+)\)", "timeout (leader: {})"),
    (r"^gave up: \d+ grasps", "gave up: the grasps failed"),
    (r"^gave up: \d+ withdrawals", "gave up: the object was not found"),
    (r"^infeasible QP", "infeasible QP"),
    (r"^simulation diverged", "simulation diverged"),
    (r"^limit: \S+ (\w+)", "limit: commanded {} over Franka's"),
    (r"^worker died", "worker died"),
    (r"^error: ", "isot error"),
    (r"^exception: (\w+)", "exception: {}"),
)


def failure_class(failure: str) -> str:
    """The class of a trial's failure, without the trial's numbers (the text itself when no class matches)."""
    for pattern, label in FAILURE_CLASSES:
        match = re.match(pattern, failure)
        if match:
            return label.format(*match.groups())
    return failure


def failure_taxonomy(rows: Sequence[dict]) -> list[dict]:
    """The failed trials counted by (state the follower was in, class of the failure), most frequent first."""
    counts = collections.Counter(
        (row.get("failure_state") or "-", failure_class(row["failure"])) for row in rows if not row["success"]
    )
    return [
        {"state": state, "cause": cause, "count": count}
        for (state, cause), count in sorted(counts.items(), key=lambda item: (-item[1], item[0]))
    ]


def summarize_limits(rows: Sequence[dict]) -> dict:
    """``limits``: per source and quantity, the largest ratio over the trials (with its trial and joint) and the
    ticks over the limit summed over the trials; absent without a limits monitor (a human follower)."""
    monitored = [row for row in rows if "limits" in row]
    if not monitored:
        return {}
    out: dict = {}
    for source in monitored[0]["limits"]:
        out[source] = {}
        for quantity in monitored[0]["limits"][source]:
            worst = max(monitored, key=lambda row: row["limits"][source][quantity]["max_ratio"])
            out[source][quantity] = {
                **worst["limits"][source][quantity],
                "trial": worst["index"],
                "ticks_over": sum(row["limits"][source][quantity]["ticks_over"] for row in monitored),
            }
    return {"limits": out}


def table_cell(summary: Mapping) -> dict:
    """One condition and task of ``table.json``: the Table I values with their n and 95 % intervals (and, for a run
    with a measurement chain, its source and the wrist-based values from both sources)."""
    return {key: summary[key] for key in TABLE_KEYS} | {
        key: summary[key] for key in ("metrics_source", "wrist_by_source") if key in summary
    }


def table_text(table: Mapping) -> str:
    """``table.json``'s bytes."""
    return json.dumps(table, indent=2, sort_keys=True) + "\n"
