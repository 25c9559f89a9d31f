"""Complete validation of any file isot reads: schema, then compilation against the robot or MuJoCo."""

from __future__ import annotations

import re
from pathlib import Path

import mujoco

from isot_cli import constants as C
from isot_cli.config.experiment import ProtocolSpec, TaskFile
from isot_cli.config.kinds import validate_any
from isot_cli.config.source import did_you_mean, load_yaml
from isot_cli.config.stack import StackSpec
from isot_cli.config.validation import load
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
    if isinstance(model, TaskFile):
        return kind.name, _check_task(model, robot)
    if isinstance(model, ProtocolSpec):
        return kind.name, _check_protocol(model)
    return kind.name, []


def _check_protocol(protocol: ProtocolSpec) -> list[Problem]:
    available = sorted(p.stem for p in C.TASKS_DIR.glob("*.yaml") if p.stem != "protocol")
    problems = [protocol.source.problem(("tasks", i), f"no task file {name}.yaml{did_you_mean(name, available)} "
                                                      f"(valid: {', '.join(available)})")
                for i, name in enumerate(protocol.tasks) if name not in available]
    if problems:
        raise InputError(problems)
    return []


def _check_task(task: TaskFile, robot: RobotKinematics) -> list[Problem]:
    """A task file's scene exists and every state's stack file exists and compiles."""
    problems, warnings = [], []
    if task.scene not in C.SCENES:
        problems.append(task.source.problem(("scene",), f"unknown scene {task.scene!r}"
                                                        f"{did_you_mean(task.scene, C.SCENES)} (valid: "
                                                        f"{', '.join(C.SCENES)})"))
    available = sorted(p.stem for p in C.STACKS_DIR.glob("*.yaml"))
    for name, state in task.states.items():
        path = C.STACKS_DIR / f"{state.stack}.yaml"
        if not path.exists():
            problems.append(task.source.problem(("states", name, "stack"), f"no stack file {path.name}"
                                                f"{did_you_mean(state.stack, available)} (valid: "
                                                f"{', '.join(available)})"))
            continue
        warnings += compile_stack(load(StackSpec, path), robot).warnings
    if problems:
        raise InputError(problems)
    return warnings


def bundled_files() -> list[Path]:
    """Every file the project ships that isot reads."""
    files = sorted(C.STACKS_DIR.glob("*.yaml")) + sorted(C.TASKS_DIR.glob("*.yaml"))
    return files + sorted(C.SCENES_DIR.glob("*.xml")) + sorted(C.ROBOTS_DIR.glob("*/*.xml"))
