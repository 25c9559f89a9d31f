"""``isot run TASK_FILE``: trials of one task under one condition, written to a run directory."""

from __future__ import annotations

import datetime
from pathlib import Path
from typing import Annotated

import typer
from rich.progress import Progress

from isot_cli import constants as C
from isot_cli.cli.common import console, error_edge
from isot_cli.report.markdown import render
from isot_cli.trial.plan import plan_trial
from isot_cli.trial.runner import load_task, run_condition


def default_out(task: str, condition: str) -> Path:
    stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
    return C.REPORTS_DIR / "runs" / f"{stamp}-{task}-{condition}"


def run(
    task_file: Annotated[Path, typer.Argument(help="task file, e.g. tasks/bolt_nut.yaml")],
    condition: Annotated[str, typer.Option(help="hrc (the Panda) or hhc (a human follower)")] = "hrc",
    trials: Annotated[int, typer.Option(min=1)] = 5,
    seed: Annotated[int, typer.Option(min=0)] = 0,
    out: Annotated[Path | None, typer.Option(help="run directory; default under ./reports/runs/")] = None,
    jobs: Annotated[int | None, typer.Option(min=1, help="parallel processes; default one per core")] = None,
    set_: Annotated[
        list[str] | None,
        typer.Option("--set", help="override: dotted.key=value (value as YAML; list items as levels[0].tasks[1].gain)"),
    ] = None,
) -> None:
    """Run the trials; write manifest.json, trial_NNNN.npz/json, metrics.json and report.md. The task's scene and
    stacks resolve from the task file (a path, or a name looked up next to it, in the sibling stacks/ and scenes/,
    then in the bundled library)."""
    with error_edge():
        task = load_task(task_file, set_ or [])
        plan = plan_trial(task, condition)
        directory = out or default_out(task.name, condition)
        with Progress(console=console, transient=True) as progress:
            bar = progress.add_task(f"{task.name} {condition.upper()}", total=trials)
            metrics = run_condition(plan, trials, seed, directory, jobs, progress=lambda n: progress.advance(bar, n))
        (directory / "report.md").write_text(render(directory))
    summary = metrics["summary"]
    latency = "n/a" if summary["latency_s"] is None else f"{summary['latency_s']:.2f} s"
    console.print(
        f"{task.name} {condition.upper()}: success {summary['success_rate']:.2f}, latency {latency} -> {directory}"
    )
