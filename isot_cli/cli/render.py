"""``isot render RUN_DIR``: a trial's video, rendered headless from its replay log."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.progress import Progress

from isot_cli import constants as C
from isot_cli.cli.common import console, error_edge
from isot_cli.report.video import Clip, parse_size, render_clip
from isot_cli.trial.replay import load_replay


def render(
    run_dir: Annotated[Path, typer.Argument(help="a run directory (isot run, or one of isot compare's)")],
    output: Annotated[Path, typer.Option("-o", "--output", help="the video: .mp4 or .gif")],
    trial: Annotated[int | None, typer.Option(min=0, help="trial index; default: the first with a log")] = None,
    camera: Annotated[
        str, typer.Option(help="a camera of the scene: overview, tracking_camera, detection_camera (HRC)")
    ] = C.OVERVIEW_CAMERA,
    fps: Annotated[float, typer.Option(min=1, max=120, help="frames per second [1/s]")] = 30.0,
    size: Annotated[str, typer.Option(help="frame size WxH [px]")] = "640x480",
    start: Annotated[float, typer.Option(min=0, help="first frame's simulated time [s]")] = 0.0,
    duration: Annotated[
        float | None, typer.Option(min=0.01, help="simulated time to render [s]; default: to the trial's end")
    ] = None,
) -> None:
    """Render a trial from its replay log to MP4 or GIF, with the time, the switching state and the last
    transition's cause on every frame."""
    with error_edge():
        width, height = parse_size(size)
        replay = load_replay(run_dir, trial)
        clip = Clip(camera, width, height, fps, start, replay.end - start if duration is None else duration)
        with Progress(console=console, transient=True) as progress:
            bar = progress.add_task(f"trial {replay.trial['index']} {camera}", total=len(clip.times))
            count = render_clip(replay, clip, output, progress=lambda n: progress.advance(bar, n))
    warning = "" if replay.model_matches else " (warning: the scene's model differs from the one the run recorded)"
    console.print(
        f"{output}: trial {replay.trial['index']}, {camera}, {count} frames, {width}x{height}, {fps:g} fps, "
        f"{clip.start:g}-{clip.start + clip.duration:g} s{warning}"
    )
