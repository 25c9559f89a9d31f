"""The installed environment: every dependency imports and headless rendering works (catches a missing install
step on a fresh machine)."""

import importlib
import os

import mujoco
import numpy as np
import pytest

from isot_cli import constants as C
from isot_cli.models.scene import load_scene, reset_home


@pytest.mark.parametrize("module", ["open3d", "sklearn", "matplotlib", "scipy", "placo", "typer", "rich", "yaml"])
def test_dependency_imports(module):
    importlib.import_module(module)


def test_headless_depth_render_of_the_detection_camera():
    os.environ.setdefault("MUJOCO_GL", "egl")
    model = load_scene("bolt_nut").model
    data = mujoco.MjData(model)
    reset_home(model, data)
    with mujoco.Renderer(model, 120, 160) as renderer:
        renderer.enable_depth_rendering()
        renderer.update_scene(data, camera=C.DETECTION_CAMERA)
        depth = renderer.render()
    assert depth.shape == (120, 160)
    # the hand points down from ~0.49 m above the table: the table fills the view at about that depth
    assert 0.3 < float(np.median(depth)) < 0.7
