"""``isot view RUN_DIR``: replay a trial in MuJoCo's interactive viewer."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Annotated

import typer

from isot_cli.cli.common import EXIT_INPUT, error_edge
from isot_cli.report.video import watch
from isot_cli.trial.replay import load_replay


def no_display() -> str | None:
    """Why the viewer cannot open a window here, or None (GLFW is tried: MuJoCo would end the process if its own
    initialization failed)."""
    name = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    if not name:
        return "no display (DISPLAY / WAYLAND_DISPLAY is not set)"
    import glfw

    glfw.ERROR_REPORTING = "ignore"
    if not glfw.init():
        return f"cannot open the display {name!r}"
    glfw.terminate()
    return None


def view(
    run_dir: Annotated[Path, typer.Argument(help="a run directory (isot run, or one of isot compare's)")],
    trial: Annotated[int | None, typer.Option(min=0, help="trial index; default: the first with a log")] = None,
) -> None:
    """Replay a trial in MuJoCo's viewer at real time: space pauses and resumes, the right / left arrow steps one
    replay sample."""
    with error_edge():
        replay = load_replay(run_dir, trial)
    problem = no_display()
    if problem is not None:
        print(f"error: isot view needs a display: {problem}; `isot render` writes a video without one", file=sys.stderr)
        raise typer.Exit(EXIT_INPUT)
    watch(replay)
