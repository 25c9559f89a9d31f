"""Composing the MuJoCo models: robot + scene + humans + objects + tactile pads, as one ``MjSpec``."""

from isot_cli.models.scene import SceneModel, build_spec, load_scene

__all__ = ["SceneModel", "build_spec", "load_scene"]
