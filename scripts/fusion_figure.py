"""docs/figures/fusion_topologies.png: each bundled manipulate stack's split of the hand's six task-space directions
between vision (the pose task 'ee') and touch (the force task), read from the stack files, with the gripper's
closing direction (the integral grip law in every topology).

    .venv/bin/python scripts/fusion_figure.py
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

from isot_cli import constants as C  # noqa: E402
from isot_cli.config.stack import StackSpec  # noqa: E402
from isot_cli.config.validation import load  # noqa: E402
from isot_cli.control.fusion import directions  # noqa: E402

OUT = Path(__file__).resolve().parent.parent / "docs" / "figures" / "fusion_topologies.png"
STACKS = ("manipulate", "manipulate_hybrid", "manipulate_shared")
DIRECTIONS = ("x", "y", "z", "rx", "ry", "rz", "grip")
COLOURS = {"vision": "#4c72b0", "touch": "#dd8452", "both": "#8172b2", "free": "#eeeeee"}


def split(stack: StackSpec) -> list[str]:
    """Who controls each of DIRECTIONS (``control.fusion.directions``; the gripper: its grip-force law)."""
    position, rotation, force = directions(stack)
    vision, touch = position + rotation, force + [False] * 3
    owners = ["both" if v and f else "vision" if v else "touch" if f else "free" for v, f in zip(vision, touch)]
    return owners + ["touch" if stack.grip_force is not None else "free"]


def main() -> None:
    fig, axes = plt.subplots(1, len(STACKS), figsize=(10, 2.6), sharey=True)
    for ax, name in zip(axes, STACKS):
        stack = load(StackSpec, C.STACKS_DIR / f"{name}.yaml")
        for k, owner in enumerate(split(stack)):
            ax.barh(k, 1.0, color=COLOURS[owner], edgecolor="black", linewidth=0.5)
            ax.text(0.5, k, owner, ha="center", va="center", fontsize=8)
        ax.set_title(f"{stack.fusion} ({name})", fontsize=9)
        ax.set_xticks([])
        ax.set_yticks(range(len(DIRECTIONS)), DIRECTIONS)
        ax.invert_yaxis()
    fig.legend(handles=[Patch(color=c, label=o) for o, c in COLOURS.items()], loc="lower center", ncol=4, fontsize=8)
    fig.suptitle(
        "manipulate: who drives each direction of the hand (positions: base axes; rotations: target frame)", fontsize=9
    )
    fig.tight_layout(rect=(0, 0.1, 1, 0.95))
    OUT.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(OUT, dpi=110)
    print(OUT)


if __name__ == "__main__":
    main()
