"""``isot validate PATH...``: check files of any kind; exit 0 when all are valid, 2 otherwise."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from isot_cli.checks import bundled_files, check_file
from isot_cli.cli.common import EXIT_INPUT, console, print_problems
from isot_cli.control.kinematics import RobotKinematics
from isot_cli.errors import InputError


def expand(paths: list[Path]) -> list[Path]:
    out: list[Path] = []
    for path in paths:
        if path.is_dir():
            out += sorted(p for p in path.rglob("*") if p.suffix.lower() in (".yaml", ".yml", ".xml"))
        else:
            out.append(path)
    return out


def validate(paths: Annotated[list[Path] | None, typer.Argument(
        help="files or folders; default: every bundled file")] = None) -> None:
    """Validate stack files and MJCF models: schema, names, dimensions, rank, compilation."""
    files = expand(paths) if paths else bundled_files()
    robot = RobotKinematics()
    failed = False
    for path in files:
        try:
            kind, warnings = check_file(path, robot)
        except InputError as exc:
            print_problems(exc.problems)
            failed = True
            continue
        for warning in warnings:
            print(f"{warning} [warning]", file=sys.stderr)
        console.print(f"ok  {path} ({kind})")
    if failed:
        raise typer.Exit(EXIT_INPUT)
