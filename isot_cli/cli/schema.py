"""``isot schema``: the JSON Schema of each YAML file kind, for editor completion."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from isot_cli.cli.common import EXIT_INPUT
from isot_cli.config.kinds import KINDS
from isot_cli.config.source import did_you_mean


def schema(
    kind: Annotated[str | None, typer.Argument(help=f"one of: {', '.join(KINDS)}; default: all")] = None,
    out: Annotated[Path | None, typer.Option(help="write <kind>.schema.json files into this folder")] = None,
) -> None:
    """Print (or write) the JSON Schema of the file kinds."""
    if kind is not None and kind not in KINDS:
        typer.echo(
            f"schema: kind: unknown kind {kind!r}{did_you_mean(kind, KINDS)} (valid: {', '.join(KINDS)})", err=True
        )
        raise typer.Exit(EXIT_INPUT)
    schemas = {name: k.model.model_json_schema() for name, k in KINDS.items() if kind in (None, name)}
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        for name, body in schemas.items():
            (out / f"{name}.schema.json").write_text(json.dumps(body, indent=2) + "\n")
        return
    typer.echo(json.dumps(schemas[kind] if kind else schemas, indent=2))
