"""Where the trained perception models live, and the record a training run returns.

The package ships the *datasets* and the *fitted models* (``isot_cli/perception/data/*.npz``, both written by
``isot train``). A model file holds plain arrays (no pickle) and is read at run time without scikit-learn, so a
run's numbers do not depend on the installed scikit-learn or SciPy; only ``isot train`` fits. A model records
its dataset's sha256 and the library versions of its fit (:func:`fit_record`).

Each dataset records what it was made from (:data:`PROVENANCE`, in the ``.npz`` and in the summary JSON): the
sha256 of every MJCF file its generator compiles and of everything those include (``mju_getXMLDependencies``),
keyed by the path relative to the library (``robots/panda/panda.xml``); the sha256 of the MJCF text of the model
the generator builds in Python (``MjSpec.to_xml``: the skin and pads of the tactile rig, the detector's 24 objects
and camera); the generator's protocol constants; the ``isot train`` options; the library versions
(:func:`isot_cli.environment.versions`). :func:`stale`
compares a dataset's record with what ``isot train`` would use now (``isot validate`` warns, a test fails).
"""

from __future__ import annotations

import hashlib
import json
import zipfile
from pathlib import Path
from typing import Any, NamedTuple

import mujoco
import numpy as np

from isot_cli import constants as C
from isot_cli import environment
from isot_cli.errors import IsotError

#: The bundled datasets; ``isot train ... --out`` defaults here so that a retrained dataset is the one used.
DEFAULT_DIR = Path(__file__).resolve().parent / "data"
DETECTOR_DATASET = "detector_dataset.npz"
TACTILE_DATASET = "tactile_dataset.npz"
#: The fitted models (plain arrays) and the summary key of their :func:`fit_record`.
DETECTOR_MODEL = "detector_model.npz"
TACTILE_MODEL = "tactile_model.npz"
FIT = "fit"
#: The last training run's summary (the printed JSON line), read by the report.
DETECTOR_SUMMARY = "detector_summary.json"
TACTILE_SUMMARY = "tactile_summary.json"
#: ``realism`` -> (the tactile model's file, its summary's): the lab model reads the taxels through their errors.
TACTILE_FILES = {
    "lab": (TACTILE_MODEL, TACTILE_SUMMARY),
    "ideal": ("tactile_model_ideal.npz", "tactile_summary_ideal.json"),
}
DETECTOR_CONFUSION = "detector_confusion.png"
#: The datasets' kinds: file name -> the command that makes it.
DATASETS = {DETECTOR_DATASET: "isot train detector", TACTILE_DATASET: "isot train tactile"}
#: The npz entry (JSON text) and the summary key holding what a dataset was made from.
PROVENANCE = "provenance"


class TrainingError(IsotError):
    """A model that cannot be fitted from its dataset (``isot train``)."""


def refit_options(dataset: Path) -> dict:
    """The ``isot train`` options a dataset was made with (``--refit`` fits its model again with them)."""
    record = recorded(dataset) if Path(dataset).is_file() else None
    if record is None:
        raise TrainingError(f"--refit needs a dataset with its record at {dataset}")
    return record["options"]


def arrays_sha256(path: Path) -> str:
    """sha256 of an npz file's arrays (names, dtypes, shapes and bytes, in name order; its :data:`PROVENANCE`
    record left out): the same for the same data, unlike the file's bytes, whose zip entries carry the time they
    were written."""
    digest = hashlib.sha256()
    with np.load(path, allow_pickle=False) as data:
        for name in sorted(set(data.files) - {PROVENANCE}):
            array = np.ascontiguousarray(data[name])
            digest.update(f"{name} {array.dtype.str} {array.shape}\n".encode())
            digest.update(array.tobytes())
    return digest.hexdigest()


def fit_record(dataset: Path) -> dict:
    """What a fitted model is made from: its dataset's sha256, the versions of the libraries the fit ran on and the
    lock (:mod:`isot_cli.environment`)."""
    return {
        "dataset": library_name(dataset),
        "dataset_sha256": arrays_sha256(dataset),
        "versions": environment.versions(),
        "lock_sha256": environment.lock().sha256,
    }


class TrainingResult(NamedTuple):
    summary: dict  #: printed as the last JSON line (accuracy, or r2 and rmse_n, and the counts)
    files: list[Path]  #: everything written


def sha256(data: bytes | str) -> str:
    return hashlib.sha256(data.encode() if isinstance(data, str) else data).hexdigest()


def library_name(path: Path) -> str:
    """``path`` relative to the library (the repository's top level in a checkout), as a POSIX path."""
    path = Path(path).resolve()
    root = C.LIBRARY_DIR.resolve()
    return path.relative_to(root).as_posix() if path.is_relative_to(root) else path.name


def model_files(*paths: Path) -> dict[str, str]:
    """sha256 of the contents of the MJCF files ``paths`` and of every file they include or load, recursively
    (MuJoCo's own ``mju_getXMLDependencies``), keyed by :func:`library_name`, sorted."""
    files = {Path(f) for path in paths for f in mujoco.mju_getXMLDependencies(str(Path(path).resolve()))}
    return dict(sorted((library_name(f), sha256(f.read_bytes())) for f in files))


def mjcf_sha256(spec: mujoco.MjSpec) -> str:
    """sha256 of a spec's MJCF text (``to_xml``: canonical, without comments or file paths)."""
    return sha256(spec.to_xml())


def jsonable(value: Any) -> Any:
    """Tuples, named tuples, numpy scalars and arrays, enums as JSON values (named tuples as objects, enums by
    name)."""
    if hasattr(type(value), "__members__"):  # a MuJoCo (pybind11) or Python enum
        return value.name
    if hasattr(value, "_asdict"):
        return {k: jsonable(v) for k, v in value._asdict().items()}
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [jsonable(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value)
    return value


def provenance(
    generator: str, model_files: dict[str, str], generated_mjcf: dict[str, str], protocol: dict, options: dict
) -> dict:
    """The record of what a dataset is made from (see the module docstring)."""
    return {
        "generator": generator,
        "model_files": model_files,
        "generated_mjcf": generated_mjcf,
        "protocol": jsonable(protocol),
        "options": jsonable(options),
        "versions": environment.versions(),
    }


def provenance_entry(record: dict) -> np.ndarray:
    """The record as the dataset's :data:`PROVENANCE` entry: JSON text (a 0-d string array, no pickle)."""
    return np.array(json.dumps(record, sort_keys=True))


def recorded(path: Path) -> dict | None:
    """The record a dataset holds, or ``None`` when it holds none (made before datasets recorded one); a file that
    is no npz archive raises ``ValueError``."""
    try:
        data = np.load(path, allow_pickle=False)
    except (ValueError, zipfile.BadZipFile):
        raise ValueError("not an npz archive") from None
    if not isinstance(data, np.lib.npyio.NpzFile):
        raise ValueError("not an npz archive (a single array)")
    with data:
        return json.loads(str(data[PROVENANCE])) if PROVENANCE in data.files else None


def tactile_files(realism: str) -> tuple[str, str]:
    """The tactile model's and its summary's file names under ``realism`` (``lab`` or ``ideal``)."""
    try:
        return TACTILE_FILES[realism]
    except KeyError:
        raise TrainingError(f"unknown realism {realism!r} (valid: {', '.join(TACTILE_FILES)})") from None
