"""Whether a shipped dataset is stale: its record (``store.recorded``) against what the trainers would record now.
It sits above the trainers (which write datasets through :mod:`isot_cli.perception.store`), so the store stays a leaf
of the import graph."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

from isot_cli.perception.store import DATASETS, DETECTOR_DATASET, TACTILE_DATASET, recorded, sha256


def current(generator: str) -> dict:
    """What ``generator`` (``isot train detector`` or ``isot train tactile``) would record now, with the options of
    the shipped datasets (the commands' defaults)."""
    make: Callable[[], dict]
    if generator == DATASETS[DETECTOR_DATASET]:
        from isot_cli.perception.detection_training import provenance as make  # Open3D: only when asked
    elif generator == DATASETS[TACTILE_DATASET]:
        from isot_cli.perception.tactile_training import provenance as make
    else:
        raise ValueError(f"unknown dataset generator {generator!r}")
    return make()


def _short(value: Any) -> str:
    text = json.dumps(value, sort_keys=True)
    return text if len(text) <= 40 else f"sha256 {sha256(text)[:12]}"


def differences(made: dict, now: dict) -> list[str]:
    """What differs between a dataset's record and the current one, as ``made from X sha256 a, now b`` clauses:
    its model files, its generated MJCF, its protocol. The options (seed, sample counts) are not compared - a
    dataset made with other options is another dataset, not a stale one - and the MuJoCo version is named only
    beside another difference (the other libraries do not change a dataset's numbers, only a fit's)."""
    out = []
    for part, what in (("model_files", "{}"), ("generated_mjcf", "the generated MJCF of {}")):
        old, new = made.get(part, {}), now[part]
        for name in sorted(set(old) | set(new)):
            if name not in old:
                out.append(f"made without {what.format(name)}, now sha256 {new[name][:12]}")
            elif name not in new:
                out.append(f"made from {what.format(name)} sha256 {old[name][:12]}, now not used")
            elif old[name] != new[name]:
                out.append(f"made from {what.format(name)} sha256 {old[name][:12]}, now {new[name][:12]}")
    old, new = made.get("protocol", {}), now["protocol"]
    for name in sorted(set(old) | set(new)):
        if old.get(name) != new.get(name):
            before = _short(old[name]) if name in old else "no value"
            after = _short(new[name]) if name in new else "no value"
            out.append(f"made with {name} {before}, now {after}")
    made_with = made.get("versions", {"mujoco": made.get("mujoco")})  # an older record names MuJoCo only
    if out and made_with.get("mujoco") != now["versions"]["mujoco"]:
        out.append(f"made with MuJoCo {made_with.get('mujoco')}, now {now['versions']['mujoco']}")
    return out


def stale(path: Path, generator: str | None = None) -> str | None:
    """Why the dataset at ``path`` is not what ``isot train`` makes from the current models (one line: what it
    was made from, what there is now, the command to run), or ``None`` when it is. ``generator`` defaults to the
    dataset's record, else to its file name."""
    path = Path(path)
    made = recorded(path)
    generator = generator or (made or {}).get("generator") or DATASETS.get(path.name)
    if generator is None or generator not in DATASETS.values():
        raise ValueError(f"not a perception dataset (no record, and not named {' or '.join(DATASETS)})")
    if made is None:
        return f"records no model hashes (made before datasets recorded them); regenerate with {generator}"
    clauses = differences(made, current(generator))
    return f"{'; '.join(clauses)}; regenerate with {generator}" if clauses else None
