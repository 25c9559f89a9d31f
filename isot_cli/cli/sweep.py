"""``isot sweep FILE``: a parameter sweep or Monte-Carlo study, resumable, on the local or the Ray backend."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    ProgressColumn,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.text import Text

from isot_cli import constants as C
from isot_cli.cli.common import console, error_edge
from isot_cli.report.sweep import write_report
from isot_cli.trial.engine import BACKENDS, make_backend
from isot_cli.trial.sweep import open_sweep, plan_sweep, run_sweep

#: Exit code of an interrupted sweep (as a shell reports SIGINT).
EXIT_INTERRUPTED = 130


class RateColumn(ProgressColumn):
    """Finished trials per second (over the last half minute)."""

    def render(self, task) -> Text:
        speed = task.finished_speed or task.speed
        return Text("- trials/s" if speed is None else f"{speed:.2f} trials/s", style="progress.data.speed")


def _duration(seconds: float) -> str:
    minutes, seconds = divmod(int(round(seconds)), 60)
    hours, minutes = divmod(minutes, 60)
    return f"{hours}h{minutes:02d}m{seconds:02d}s" if hours else f"{minutes}m{seconds:02d}s"


def sweep(
    file: Annotated[Path, typer.Argument(help="sweep file, e.g. sweeps/latency.yaml")],
    out: Annotated[Path | None, typer.Option(help="sweep directory; default ./reports/sweeps/<name>")] = None,
    jobs: Annotated[
        int | None,
        typer.Option(min=1, help="parallel trials; default one per core (local) or the cluster's CPUs (ray)"),
    ] = None,
    backend: Annotated[str, typer.Option(help=f"where trials run: {' or '.join(BACKENDS)}")] = "local",
    address: Annotated[
        str | None, typer.Option(help="Ray cluster address (default: RAY_ADDRESS, else a local Ray instance)")
    ] = None,
    resume: Annotated[
        bool, typer.Option("--resume", help="continue the sweep in --out: run only the missing trials")
    ] = False,
    trials: Annotated[int | None, typer.Option(min=1, help="trials per grid point (override the file's)")] = None,
    seed: Annotated[int | None, typer.Option(min=0, help="override the file's seed")] = None,
    keep_logs: Annotated[
        bool, typer.Option("--keep-logs", help="also write every trial's time series (logs/point_PPPP/trial_KKKK.npz)")
    ] = False,
    set_: Annotated[list[str] | None, typer.Option("--set", help="override in the task: dotted.key=value")] = None,
) -> None:
    """Run every trial of the sweep: trials per grid point, each with its own seed and random draws; write
    DIR/manifest.json, DIR/trials.jsonl (one line per trial as it finishes), DIR/summary.json and DIR/report.md
    with plots. Killed, it loses at most the trials in flight: --resume runs the rest."""
    with error_edge():
        plan = plan_sweep(file, set_ or [], trials, seed)
        directory = out or C.REPORTS_DIR / "sweeps" / plan.sweep.name
        state = open_sweep(plan, directory, resume, keep_logs)
        total = len(state.done) + len(state.jobs)
        failed = sum(not r["success"] for r in state.done)
        todo = len(state.jobs)
        if todo:
            console.print(
                f"{plan.sweep.name}: {len(plan.points)} points x {plan.trials} trials, {plan.task.name} "
                f"{plan.sweep.condition.upper()}; {todo} to run"
                + (f", {len(state.done)} done before" if state.done else "")
                + f" -> {directory}"
            )
        columns = (
            TextColumn("{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("[red]{task.fields[failed]} failed"),
            RateColumn(),
            TextColumn("ETA"),
            TimeRemainingColumn(),
            TimeElapsedColumn(),
        )
        try:
            with Progress(*columns, console=console, transient=True) as progress:
                bar = progress.add_task(plan.sweep.name, total=total, completed=len(state.done), failed=failed)

                def advance(record: dict) -> None:
                    nonlocal failed
                    failed += not record["success"]
                    progress.update(bar, advance=1, failed=failed)

                pool = make_backend(backend, jobs, address) if todo else None
                result = run_sweep(plan, state, pool, keep_logs, advance, backend, jobs)
        except KeyboardInterrupt:
            console.print(
                f"{plan.sweep.name}: interrupted; the finished trials are in {directory / 'trials.jsonl'}"
                f"; isot sweep {file} --out {directory} --resume runs the rest"
            )
            raise typer.Exit(EXIT_INTERRUPTED) from None
        report = write_report(directory)
    rate = f", {result.ran / result.wall_time_s:.2f} trials/s" if result.ran and result.wall_time_s else ""
    console.print(
        f"{plan.sweep.name}: {result.trials} trials ({result.ran} run now"
        f"{rate}, {_duration(result.wall_time_s)}), {result.trials - result.failed} succeeded, "
        f"{result.failed} failed, {len(plan.points)} points -> {directory / 'summary.json'}, {report}"
    )
