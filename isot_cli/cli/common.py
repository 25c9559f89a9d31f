"""What every command shares: the consoles and the error edge."""

from __future__ import annotations

import contextlib
import sys

import typer
from rich.console import Console

from isot_cli.errors import InfeasibleError, InputError, IsotError

console = Console(highlight=False, soft_wrap=True)
err_console = Console(stderr=True, highlight=False, soft_wrap=True)

EXIT_INPUT = 2
EXIT_FAILURE = 1


def print_problems(problems) -> None:
    for problem in problems:
        print(str(problem), file=sys.stderr)


@contextlib.contextmanager
def error_edge():
    """Turn isot's exceptions into one line per problem and an exit code; never a traceback."""
    try:
        yield
    except InputError as exc:
        print_problems(exc.problems)
        raise typer.Exit(EXIT_INPUT) from None
    except InfeasibleError as exc:
        print(f"error: {exc}", file=sys.stderr)
        raise typer.Exit(EXIT_FAILURE) from None
    except IsotError as exc:
        print(f"error: {exc}", file=sys.stderr)
        raise typer.Exit(EXIT_FAILURE) from None
