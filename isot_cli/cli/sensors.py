"""``isot sensors [TASK_FILE]``: the simulated sensors' datasheet under the task's error models
(:mod:`isot_cli.perception.sensor_errors.datasheet`); the last line of output is one JSON object."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from isot_cli import constants as C
from isot_cli.cli.common import console, error_edge


def sensors(
    task_file: Annotated[Path, typer.Argument(help="task file")] = C.TASKS_DIR / "bolt_nut.yaml",
    seed: Annotated[int, typer.Option(min=0, help="seed of the probes; trial 0's calibration errors of this seed")] = 0,
    set_: Annotated[list[str] | None, typer.Option("--set", help="override: dotted.key=value (value as YAML)")] = None,
) -> None:
    """Characterise each simulated sensor under the task's ``perception.errors``: depth SD on plane probes and
    invalid pixels, keypoint error classes, taxel hysteresis and force error, calibration errors; each figure
    beside the literature value it should meet (docs/sensing.md)."""
    from isot_cli.perception.sensor_errors.datasheet import datasheet
    from isot_cli.trial.collab import SENSOR_ERROR_STREAM, trial_setup, trial_stream
    from isot_cli.trial.runner import load_task

    with error_edge():
        task = load_task(task_file, set_ or [])
        figures = datasheet(task, seed, trial_stream(trial_setup(task, 0, seed), SENSOR_ERROR_STREAM))
    table = Table(title=f"{task.name}: sensors under perception.errors (realism {task.perception.realism})")
    for column in ("figure", "measured", "literature / declared"):
        table.add_column(column)
    for figure in figures:
        table.add_row(figure.label, f"{figure.value:.4g}", figure.literature)
    console.print(table)
    typer.echo(json.dumps({"task": task.name, **{f.key: round(f.value, 6) for f in figures}}))
