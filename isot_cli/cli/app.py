"""The ``isot`` Typer application."""

from __future__ import annotations

from typing import Annotated

import typer

from isot_cli import __version__
from isot_cli.cli.compare import compare_app
from isot_cli.cli.doctor import doctor
from isot_cli.cli.init import init
from isot_cli.cli.metrics import metrics
from isot_cli.cli.reach import reach
from isot_cli.cli.render import render
from isot_cli.cli.report import report
from isot_cli.cli.run import run
from isot_cli.cli.schema import schema
from isot_cli.cli.sensors import sensors
from isot_cli.cli.sweep import sweep
from isot_cli.cli.train import train_app
from isot_cli.cli.validate import validate
from isot_cli.cli.view import view

app = typer.Typer(
    name="isot",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    help="Intuitive stack-of-tasks experiment runner: YAML stacks -> PlaCo controller -> MuJoCo trials.",
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"isot {__version__}")
        raise typer.Exit()


@app.callback()
def root(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="print the version and exit")
    ] = False,
) -> None:
    """isot: visuo-tactile human-robot collaboration experiments (iSoT)."""


app.command()(validate)
app.command()(init)
app.command()(schema)
app.command()(reach)
app.command()(run)
app.command()(sweep)
app.command()(report)
app.command()(metrics)
app.command()(render)
app.command()(view)
app.command()(doctor)
app.command()(sensors)
app.add_typer(compare_app, name="compare")
app.add_typer(train_app, name="train")


def main() -> None:
    app()
