"""``isot metrics DIR``: recompute the metrics of saved runs from their trial logs, without simulating."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from isot_cli.cli.common import error_edge
from isot_cli.errors import InputError, Problem
from isot_cli.metrics.run import table_cell, table_text
from isot_cli.report.fusion import TABLE as FUSION_TABLE
from isot_cli.report.markdown import render
from isot_cli.trial.runner import metrics_text, recompute_metrics


def _run_label(manifest: dict) -> str:
    """The run's column in table.json: its condition, ``-oracle`` for the ground-truth ablation."""
    return manifest["condition"] + ("-oracle" if manifest.get("ablation") else "")


def recompute(directory: Path) -> dict[Path, str]:
    """The recomputed files and their text: ``metrics.json`` of a run directory, or of each run of a compare
    directory with its ``table.json``; ``report.md`` where there is one."""
    if (directory / FUSION_TABLE).exists():
        raise InputError(
            [
                Problem(
                    str(directory),
                    None,
                    "",
                    f"a fusion comparison: isot compare fusion computes its {FUSION_TABLE}; isot report re-renders "
                    "its report, and isot metrics recomputes each of its run directories",
                )
            ]
        )
    if (directory / "manifest.json").exists():
        runs, table = [directory], None
    elif (directory / "table.json").exists():
        runs = sorted(p.parent for p in directory.glob("*/manifest.json"))
        table = {"protocol": json.loads((directory / "table.json").read_text())["protocol"], "conditions": {}}
    else:
        raise InputError(
            [
                Problem(
                    str(directory),
                    None,
                    "",
                    "neither a run directory (manifest.json) nor a compare directory (table.json)",
                )
            ]
        )
    files = {}
    for run in runs:
        if not any(run.glob("trial_*.json")):
            raise InputError([Problem(str(run), None, "", "no trial_*.json to compute metrics from")])
        metrics = recompute_metrics(run)
        files[run / "metrics.json"] = metrics_text(metrics)
        if table is not None:
            manifest = json.loads((run / "manifest.json").read_text())
            table["conditions"].setdefault(_run_label(manifest), {})[manifest["task"]] = table_cell(metrics["summary"])
    if table is not None:
        files[directory / "table.json"] = table_text(table)
    return files


def metrics(
    directory: Annotated[
        Path, typer.Argument(help="a run directory, or a compare directory (run directories and table.json)")
    ],
) -> None:
    """Recompute metrics.json of a run directory - or of every run of a compare directory, and its table.json and
    report.md - from the saved trials (trial_*.json and .npz). Prints each file and whether its bytes changed."""
    with error_edge():
        files = recompute(directory)
        changed = {}
        for path, text in files.items():
            changed[path] = not path.exists() or path.read_text() != text
            path.write_text(text)
        report = directory / "report.md"
        if report.exists():  # rendered from the files just written
            text = render(directory)
            changed[report] = report.read_text() != text
            report.write_text(text)
    for path, differs in changed.items():
        typer.echo(f"{path}: {'updated' if differs else 'unchanged'}")
