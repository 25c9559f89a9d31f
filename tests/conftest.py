from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # headless rendering, before mujoco is imported
for _pool in (
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "LP_NUM_THREADS",
):  # as the CLI does (trial/engine.py)
    os.environ.setdefault(_pool, "1")

import mujoco
import numpy as np
import pytest

from isot_cli.control.kinematics import RobotKinematics


@pytest.fixture(scope="session")
def robot() -> RobotKinematics:
    return RobotKinematics()


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(1234)


def random_q(robot: RobotKinematics, rng: np.random.Generator, shrink: float = 0.9) -> np.ndarray:
    middle = 0.5 * (robot.limits.lower + robot.limits.upper)
    half = 0.5 * shrink * (robot.limits.upper - robot.limits.lower)
    return rng.uniform(middle - half, middle + half)


def warnings_of(data: mujoco.MjData) -> dict[str, int]:
    return {
        mujoco.mjtWarning(i).name: int(data.warning[i].number)
        for i in range(len(data.warning))
        if data.warning[i].number
    }


def write(tmp_path, name: str, text: str):
    path = tmp_path / name
    path.write_text(text)
    return path
