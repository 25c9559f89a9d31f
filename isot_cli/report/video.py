"""Seeing a trial from its replay log (:mod:`isot_cli.trial.replay`): frames rendered headless from any camera of
the scene, with the time, the switching state and the last transition's cause drawn on them, written as MP4
(imageio-ffmpeg) or GIF (Pillow); the report's short GIFs; the interactive viewer's playback."""

from __future__ import annotations

import re
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import NamedTuple

import mujoco
import numpy as np
from PIL import Image, ImageDraw, ImageFont

from isot_cli import constants as C
from isot_cli.config.source import did_you_mean
from isot_cli.errors import InputError, Problem
from isot_cli.trial.replay import Replay, load_replay, pose, situation_at, trial_files

#: Video formats, by the output file's suffix.
FORMATS = (".mp4", ".gif")
#: Largest GIF the report links [bytes].
REPORT_GIF_BYTES = 2_000_000
#: The report's GIFs: (width, height [px], frames per second [1/s], simulated seconds per video second), tried in
#: order until the file is small enough.
REPORT_GIF_SETTINGS = ((320, 240, 8.0, 2.0), (320, 240, 5.0, 2.5), (240, 180, 4.0, 3.0))
#: Largest frame side [px].
MAX_SIDE = 4096


class Clip(NamedTuple):
    """What to render of a trial."""

    camera: str  #: a camera of the scene
    width: int  #: [px]
    height: int  #: [px]
    fps: float  #: video frames per second [1/s]
    start: float  #: first frame's simulated time [s]
    duration: float  #: simulated time covered [s]
    speed: float = 1.0  #: simulated seconds per video second

    @property
    def times(self) -> np.ndarray:
        """Simulated time of each frame [s]: ``duration * fps / speed`` frames, ``speed / fps`` apart."""
        frames = int(round(self.duration * self.fps / self.speed))
        return self.start + np.arange(frames) * self.speed / self.fps


def parse_size(text: str) -> tuple[int, int]:
    """``WxH`` -> (width, height) [px]."""
    match = re.fullmatch(r"(\d+)[xX](\d+)", text.strip())
    if match is None or not all(16 <= int(v) <= MAX_SIDE for v in match.groups()):
        raise InputError(
            [Problem("--size", None, "size", f"{text!r} is not WxH with 16 <= W, H <= {MAX_SIDE} (e.g. 640x480)")]
        )
    return int(match[1]), int(match[2])


def cameras(model: mujoco.MjModel) -> tuple[str, ...]:
    """The scene's camera names (the HHC scene has no eye-in-hand camera: the robot is not there)."""
    return tuple(model.cam(i).name for i in range(model.ncam))


def check_clip(replay: Replay, clip: Clip, path: Path) -> None:
    """Bad camera, output suffix, frame size for the format, or time window: an :class:`InputError`."""
    names = cameras(replay.model)
    problems = []
    if clip.camera not in names:
        problems.append(
            Problem(
                "--camera",
                None,
                "camera",
                f"unknown camera {clip.camera!r} in this run's scene"
                f"{did_you_mean(clip.camera, names)} (valid: {', '.join(names)})",
            )
        )
    if path.suffix.lower() not in FORMATS:
        problems.append(
            Problem(
                "-o", None, "output", f"unknown video format {path.suffix or path.name!r} (valid: {', '.join(FORMATS)})"
            )
        )
    elif path.suffix.lower() == ".mp4" and (clip.width % 2 or clip.height % 2):
        problems.append(
            Problem(
                "--size",
                None,
                "size",
                f"{clip.width}x{clip.height}: MP4 (H.264, yuv420p) needs an even width and height",
            )
        )
    if not 0 <= clip.start < replay.end:
        problems.append(
            Problem("--start", None, "start", f"{clip.start:g} s is outside the trial (0 to {replay.end:.2f} s)")
        )
    elif clip.start + clip.duration > replay.end + 1e-9:
        problems.append(
            Problem(
                "--duration",
                None,
                "duration",
                f"{clip.duration:g} s from {clip.start:g} s ends "
                f"after the trial ({replay.end:.2f} s): at most {replay.end - clip.start:.2f} s",
            )
        )
    if problems:
        raise InputError(problems)


def _font(size: int) -> ImageFont.FreeTypeFont | ImageFont.ImageFont:
    return ImageFont.load_default(size=size)


def overlay_lines(replay: Replay, t: float) -> tuple[str, str]:
    """The time and state, and the last transition with its cause, at ``t`` [s]."""
    now = situation_at(replay, t)
    last = now.transition
    cause = (
        "start"
        if last is None
        else (
            f"{last['time']:.2f} s: {last['from']} -> {last['to']}" + (f" ({last['cause']})" if last["cause"] else "")
        )
    )
    return f"t = {t:6.2f} s   state: {now.state}", f"last transition: {cause}"


def draw_overlay(frame: np.ndarray, lines: tuple[str, ...]) -> np.ndarray:
    """``lines`` on a translucent band at the top of an RGB frame (H, W, 3) uint8; each cut to the width."""
    height, width = frame.shape[:2]
    size = max(9, height // 28)
    font = _font(size)
    image = Image.fromarray(frame).convert("RGBA")
    band = Image.new("RGBA", image.size, (0, 0, 0, 0))
    draw = ImageDraw.Draw(band)
    draw.rectangle((0, 0, width, int(len(lines) * size * 1.3 + size * 0.5)), fill=(0, 0, 0, 150))
    image = Image.alpha_composite(image, band)
    draw = ImageDraw.Draw(image)
    for i, line in enumerate(lines):
        while len(line) > 4 and draw.textlength(line, font=font) > width - size:
            line = line[:-4] + "..."
        draw.text((size // 2, int(size * 0.3 + i * size * 1.3)), line, font=font, fill=(255, 255, 255, 255))
    return np.asarray(image.convert("RGB"))


class SceneRenderer:
    """RGB frames of a replayed trial from one camera, headless (MuJoCo's renderer; ``MUJOCO_GL=egl``): the
    robot's geoms (group 3) drawn, sites hidden, no shadows (software rendering would take 6 times longer)."""

    def __init__(self, replay: Replay, camera: str, width: int, height: int):
        self.replay = replay
        model = replay.model  # a private copy: its offscreen buffer may grow
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, height)
        self.data = mujoco.MjData(model)
        self.camera = model.cam(camera).id
        self.option = mujoco.MjvOption()
        self.option.geomgroup[3] = 1
        self.option.sitegroup[:] = 0
        self.renderer = mujoco.Renderer(model, height, width)

    def rgb(self, t: float, overlay: bool = True) -> np.ndarray:
        """The frame (H, W, 3) uint8 at simulated time ``t`` [s], with the overlay or without."""
        pose(self.replay, self.data, t)
        self.renderer.update_scene(self.data, camera=self.camera, scene_option=self.option)
        self.renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
        frame = self.renderer.render()
        return draw_overlay(frame, overlay_lines(self.replay, t)) if overlay else frame

    def close(self) -> None:
        self.renderer.close()


def frames(replay: Replay, clip: Clip) -> Iterator[np.ndarray]:
    """Every frame of ``clip``, with the overlay."""
    renderer = SceneRenderer(replay, clip.camera, clip.width, clip.height)
    try:
        for t in clip.times:
            yield renderer.rgb(float(t))
    finally:
        renderer.close()


def write_video(
    path: Path, images: Iterator[np.ndarray], fps: float, progress: Callable[[int], None] | None = None
) -> int:
    """Write RGB frames to ``path`` (MP4: H.264 through imageio-ffmpeg; GIF: Pillow, an adaptive 128-colour
    palette per frame, looping); returns the frame count. Pillow merges identical consecutive GIF frames: the
    overlay's clock makes every frame differ."""
    count = 0
    if path.suffix.lower() == ".mp4":
        import imageio.v2 as imageio

        writer = imageio.get_writer(
            path,
            format="FFMPEG",
            fps=fps,
            codec="libx264",
            pixelformat="yuv420p",
            quality=7,
            macro_block_size=2,
            ffmpeg_log_level="error",
        )
        with writer:  # not "as": imageio's stub types __enter__ as the base class, without append_data
            for image in images:
                writer.append_data(image)
                count += 1
                if progress is not None:
                    progress(1)
        return count
    palette = []
    for image in images:
        palette.append(Image.fromarray(image).quantize(128, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE))
        if progress is not None:
            progress(1)
    palette[0].save(
        path, save_all=True, append_images=palette[1:], duration=max(20, round(1000 / fps)), loop=0, optimize=True
    )
    return len(palette)


def render_clip(replay: Replay, clip: Clip, path: Path, progress: Callable[[int], None] | None = None) -> int:
    """Check ``clip`` against the trial and write it to ``path``; returns the frame count."""
    check_clip(replay, clip, path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return write_video(path, frames(replay, clip), clip.fps, progress)


def report_gif(run: Path, index: int, path: Path, max_bytes: int = REPORT_GIF_BYTES) -> Path | None:
    """The report's short GIF of trial ``index`` of ``run`` from the overview camera, the whole trial sped up
    (:data:`REPORT_GIF_SETTINGS`, smaller until it fits ``max_bytes``); kept when it is newer than the trial's log.
    None when no setting fits."""
    log = trial_files(run)[index].with_suffix(".npz")
    if path.is_file() and path.stat().st_mtime >= log.stat().st_mtime and path.stat().st_size <= max_bytes:
        return path
    replay = load_replay(run, index)
    for width, height, fps, speed in REPORT_GIF_SETTINGS:
        render_clip(replay, Clip(C.OVERVIEW_CAMERA, width, height, fps, 0.0, replay.end, speed), path)
        if path.stat().st_size <= max_bytes:
            return path
    path.unlink()
    return None


class Playback:
    """The interactive viewer's clock over a replay: real time, paused and resumed with space, one replay sample
    forward with the right arrow and back with the left (which pause it)."""

    SPACE, RIGHT, LEFT = 32, 262, 263  #: GLFW key codes

    def __init__(self, times: np.ndarray):
        self.times = times
        self.t = float(times[0])  #: the shown simulated time [s]
        self.paused = False

    def key(self, keycode: int) -> None:
        if keycode == self.SPACE:
            self.paused = not self.paused
        elif keycode in (self.RIGHT, self.LEFT):
            self.paused = True
            i = int(
                np.searchsorted(
                    self.times,
                    self.t + 1e-9 if keycode == self.RIGHT else self.t - 1e-9,
                    side="right" if keycode == self.RIGHT else "left",
                )
            )
            self.t = float(self.times[int(np.clip(i if keycode == self.RIGHT else i - 1, 0, len(self.times) - 1))])

    def advance(self, seconds: float) -> None:
        """Wall time ``seconds`` [s] has passed: move on as much simulated time, unless paused (stops at the end)."""
        if not self.paused:
            self.t = min(self.t + seconds, float(self.times[-1]))


def watch(replay: Replay) -> None:
    """Replay the trial in MuJoCo's interactive viewer (needs a display) until its window is closed."""
    import mujoco.viewer

    data = mujoco.MjData(replay.model)
    playback = Playback(replay.t)
    with mujoco.viewer.launch_passive(replay.model, data, key_callback=playback.key) as viewer:
        with viewer.lock():
            viewer.opt.geomgroup[3] = 1
            viewer.opt.sitegroup[:] = 0
        last = time.perf_counter()
        while viewer.is_running():
            now = time.perf_counter()
            playback.advance(now - last)
            last = now
            with viewer.lock():
                pose(replay, data, playback.t)
            lines = overlay_lines(replay, playback.t) + (
                ("paused; " if playback.paused else "") + "space: pause, right / left arrow: one sample",
            )
            viewer.set_texts((None, mujoco.mjtGridPos.mjGRID_TOPLEFT, "\n".join(lines), None))
            viewer.sync()
            time.sleep(1 / 60)
