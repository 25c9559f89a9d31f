"""Complete validation of any file isot reads: schema, then compilation against the robot or MuJoCo."""

from __future__ import annotations

import re
from pathlib import Path

import mujoco

from isot_cli import constants as C
from isot_cli.config.kinds import validate_any
from isot_cli.config.source import load_yaml
from isot_cli.config.stack import StackSpec
from isot_cli.control.compiler import compile_stack
from isot_cli.control.kinematics import RobotKinematics
from isot_cli.errors import InputError, Problem
from isot_cli.models.scene import build_spec


def check_mjcf(path: Path) -> None:
    """Compile an MJCF file; a bundled scene goes through the scene builder (humans, tactile pads)."""
    try:
        if path.resolve().parent == C.SCENES_DIR.resolve() and path.stem in C.SCENES:
            build_spec(path.stem).compile()
        else:
            mujoco.MjModel.from_xml_path(str(path))
    except (ValueError, mujoco.FatalError) as exc:
        message = " ".join(str(exc).split())
        match = re.search(r"line (\d+)", message)
        raise InputError([Problem(str(path), int(match.group(1)) if match else None, "", f"MuJoCo: {message}")]
                         ) from None


def check_file(path: str | Path, robot: RobotKinematics) -> tuple[str, list[Problem]]:
    """Validate one file of any kind; returns (kind, warnings) or raises :class:`InputError`."""
    path = Path(path)
    if path.suffix.lower() == ".xml":
        if not path.is_file():
            raise InputError([Problem(str(path), None, "", "no such file")])
        check_mjcf(path)
        return "mjcf", []
    kind, model = validate_any(load_yaml(path))
    if isinstance(model, StackSpec):
        return kind.name, compile_stack(model, robot).warnings
    return kind.name, []


def bundled_files() -> list[Path]:
    """Every file the project ships that isot reads."""
    files = sorted(C.STACKS_DIR.glob("*.yaml")) + sorted(C.TASKS_DIR.glob("*.yaml"))
    return files + sorted(C.SCENES_DIR.glob("*.xml")) + sorted(C.ROBOTS_DIR.glob("*/*.xml"))
