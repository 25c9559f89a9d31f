"""``isot report DIR``: re-render the Markdown report from saved results, without simulating."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from isot_cli.cli.common import error_edge
from isot_cli.errors import InputError, Problem
from isot_cli.report.markdown import find_runs, render


def report(
    directory: Annotated[Path, typer.Argument(help="a run directory, or a folder of them")],
    format: Annotated[str, typer.Option("--format", help="markdown")] = "markdown",
    output: Annotated[Path | None, typer.Option("-o", "--output", help="default: DIR/report.md")] = None,
) -> None:
    """Write the Table-I-style report (and its figures) of saved runs."""
    with error_edge():
        if format != "markdown":
            raise InputError([Problem("--format", None, "format", f"unknown format {format!r} (valid: markdown)")])
        if not find_runs(directory):
            raise InputError([Problem(str(directory), None, "", "no run here (no metrics.json)")])
        text = render(directory)
    target = output or directory / "report.md"
    target.write_text(text)
    typer.echo(str(target))
