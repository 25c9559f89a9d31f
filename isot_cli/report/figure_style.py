"""What every figure of the report shares: the run data it reads, one colour per switching state, the trial shown,
the state shading and legends, and saving (docs/report.md)."""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402
from matplotlib.typing import ColorType  # noqa: E402

DPI = 110


class RunData(NamedTuple):
    """One run directory as the report reads it."""

    directory: Path
    manifest: dict
    trials: list[tuple[dict, dict]]  #: (trial json, time series), in trial order


class Figure(NamedTuple):
    caption: str
    path: Path


def state_colours(runs: dict) -> dict[str, ColorType]:
    """One colour per state name (tab10, in the order the task files declare the states, over all runs)."""
    names: list[str] = []
    for run in runs.values():
        names += [s for s in states_of(run) if s not in names]
    palette = matplotlib.color_sequences["tab10"]  # the tab10 colormap's colours
    return {name: palette[i % len(palette)] for i, name in enumerate(names)}


def shown_trial(trials: list[tuple[dict, dict]]) -> tuple[dict | None, dict | None]:
    """The trial a run's figures show: the first successful one with a log, else the first with a log."""
    logged = [(meta, log) for meta, log in trials if log]
    return next(((m, lg) for m, lg in logged if m["success"]), logged[0] if logged else (None, None))


def states_of(run: RunData) -> tuple[str, ...]:
    """The task's state names in the log's index order (the manifest's config), or ``state <i>`` for a run
    recorded without them."""
    states = run.manifest.get("config", {}).get("states")
    if states:
        return tuple(states)
    top = max((int(log["state"].max()) for _, log in run.trials if log), default=-1)
    return tuple(f"state {i}" for i in range(top + 1))


def figure_name(key: tuple[str, str]) -> str:
    return f"{key[0]}_{key[1]}"


def save(fig, path: Path) -> Path:
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def state_spans(ax, log: dict, states: tuple[str, ...], colours: dict) -> set[str]:
    """Shade each stretch of the log's state in its colour; returns the states shown."""
    index = log["state"].astype(int)
    edges = np.flatnonzero(np.diff(index)) + 1
    starts, ends = np.r_[0, edges], np.r_[edges, len(index)]
    t = log["t"]
    for a, b in zip(starts, ends):
        ax.axvspan(t[a], t[min(b, len(t) - 1)], color=colours[states[index[a]]], alpha=0.15, linewidth=0)
    return {states[i] for i in np.unique(index)}


def state_handles(shown, colours: dict) -> list[Patch]:
    return [Patch(color=colours[s], alpha=0.5, label=s) for s in colours if s in shown]


def legend_below(fig, handles: list) -> None:
    """One legend for the whole figure, under its axes (none without handles: a run with no logged trial)."""
    if handles:
        fig.legend(handles=handles, loc="lower center", ncol=min(len(handles), 7), fontsize=7, frameon=False)
    fig.tight_layout(rect=(0, 0.08, 1, 1))
