"""Figures from trial logs: end-effector paths per state (paper Fig. 11), manipulability and joint deviation from
mid-range (Fig. 12), grip force during grasp and manipulation (Fig. 7c)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def _first_log(trials):
    return next(((meta, log) for meta, log in trials if log), (None, None))


def write_figures(directory: Path, runs: dict) -> list[tuple[str, Path]]:
    directory.mkdir(parents=True, exist_ok=True)
    out = []
    fig = plt.figure(figsize=(10, 4))
    for i, ((condition, task), trials) in enumerate(runs.items()):
        meta, log = _first_log(trials)
        if log is None:
            continue
        ax = fig.add_subplot(1, max(len(runs), 1), i + 1, projection="3d")
        states = log["state"].astype(int)
        for s in np.unique(states):
            sel = states == s
            ax.plot(*log["tcp"][sel].T, ".", markersize=1.5, label=f"state {s}")
        ax.set_title(f"{condition} {task}, trial {meta['index']}")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_zlabel("z [m]")
        ax.legend(fontsize=6, markerscale=4)
    path = directory / "ee_trajectories.png"
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    out.append(("End-effector trajectory per switching state (state index in the task file's order)", path))

    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for (condition, task), trials in runs.items():
        meta, log = _first_log(trials)
        if log is None:
            continue
        axes[0].plot(log["t"], log["manipulability"], label=f"{condition} {task}")
        axes[1].plot(log["t"], log["joint_deviation"], label=f"{condition} {task}")
    axes[0].set_ylabel("Eq. 7 manipulability [-]")
    axes[1].set_ylabel("|(q - q_mid) / range| [-]")
    axes[1].set_xlabel("t [s]")
    axes[0].legend(fontsize=7)
    path = directory / "manipulability_joint_deviation.png"
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    out.append(("Manipulability (Eq. 7) and joint deviation from mid-range over time", path))

    fig, ax = plt.subplots(figsize=(8, 3.5))
    for (condition, task), trials in runs.items():
        meta, log = _first_log(trials)
        if log is None:
            continue
        ax.plot(log["t"], log["pad_normal"].sum(axis=1), label=f"{condition} {task}: normal")
        tangential = np.linalg.norm(log["pad_tangential"], axis=2).max(axis=1)
        ax.plot(log["t"], tangential, "--", label=f"{condition} {task}: tangential (worst pad)")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("grasp force [N]")
    ax.legend(fontsize=7)
    path = directory / "grasp_force.png"
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    out.append(("Grasp contact force during grasping and manipulation", path))
    return out
