"""Where the trained perception models live, and the record a training run returns.

The package ships the *datasets* (``isot_cli/perception/data/*.npz``, written by ``isot train``); a model is fitted
from its dataset on first use, deterministically from the dataset's seed, and cached for the process. Fitting
takes about 2 s for the SVM and well under a second for the MLP, and shipping data rather than pickles keeps the
models valid across scikit-learn versions.
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

#: The bundled datasets; ``isot train ... --out`` defaults here so that a retrained dataset is the one used.
DEFAULT_DIR = Path(__file__).resolve().parent / "data"
DETECTOR_DATASET = "detector_dataset.npz"
TACTILE_DATASET = "tactile_dataset.npz"
#: The last training run's summary (the printed JSON line), read by the report.
DETECTOR_SUMMARY = "detector_summary.json"
TACTILE_SUMMARY = "tactile_summary.json"
DETECTOR_CONFUSION = "detector_confusion.png"


class TrainingResult(NamedTuple):
    summary: dict  #: printed as the last JSON line (accuracy, or r2 and rmse_n, and the counts)
    files: list[Path]  #: everything written
