"""``isot train detector`` and ``isot train tactile``: build the perception models' datasets in simulation, fit
them deterministically from a seed, evaluate on held-out samples. The last line of output is one JSON object."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from isot_cli.cli.common import console, error_edge
from isot_cli.perception import store

train_app = typer.Typer(no_args_is_help=True, help="Train the perception models (object detector, tactile map).")

OutOption = Annotated[Path, typer.Option(help="directory for the dataset, the model and the figures")]
SeedOption = Annotated[int, typer.Option(help="seed of the dataset and of the fit")]
RefitOption = Annotated[
    bool,
    typer.Option("--refit", help="fit the model again from the dataset in --out (its options), without simulating"),
]


@train_app.command()
def detector(
    out: OutOption = store.DEFAULT_DIR,
    seed: SeedOption = 0,
    orientations: Annotated[int, typer.Option(min=2, help="orientations rendered per class")] = 60,
    test_fraction: Annotated[float, typer.Option(min=0.05, max=0.9, help="held-out share")] = 0.25,
    refit: RefitOption = False,
) -> None:
    """Render the 24-class object dataset with the eye-in-hand depth camera, fit the SVM, write the model (plain
    arrays), the normalized confusion matrix (PNG) and report the held-out accuracy."""
    from isot_cli.perception.detection_training import train_detector

    with error_edge():
        result = train_detector(out, seed=seed, orientations=orientations, test_fraction=test_fraction, refit=refit)
    _finish(out / store.DETECTOR_SUMMARY, result)


@train_app.command()
def tactile(
    out: OutOption = store.DEFAULT_DIR,
    seed: SeedOption = 0,
    train_samples: Annotated[int, typer.Option(min=10, help="training grasps")] = 100,
    test_samples: Annotated[int, typer.Option(min=5, help="held-out grasps")] = 20,
    refit: RefitOption = False,
    realism: Annotated[
        str, typer.Option(help="lab: read the taxels through their errors (docs/sensing.md); ideal: exactly")
    ] = "lab",
) -> None:
    """Grasp objects in simulation, fit the tactile force map f = Neural(D_x, D_y, D_z) (MLP, 5 hidden neurons)
    against ``mj_contactForce`` labels, write it (plain arrays) and report its held-out R^2, RMSE [N] and RMSE as
    % of full scale."""
    from isot_cli.perception.tactile_training import train_tactile

    with error_edge():
        _, summary_name = store.tactile_files(realism)
        result = train_tactile(
            out, seed=seed, train_samples=train_samples, test_samples=test_samples, refit=refit, realism=realism
        )
    _finish(out / summary_name, result)


def _finish(summary_path: Path, result: store.TrainingResult) -> None:
    """Save the summary for the report, list what was written, print the summary as the last line."""
    summary_path.write_text(json.dumps(result.summary, indent=2, sort_keys=True) + "\n")
    for path in [*result.files, summary_path]:
        console.print(f"wrote {path}")
    typer.echo(json.dumps(result.summary))
