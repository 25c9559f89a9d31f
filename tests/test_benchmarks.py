"""benchmarks/: every script imports (its names resolve against the package) and has a main; running them is the
benchmarks' job, not the tests' (they measure wall time)."""

import importlib.util
from pathlib import Path

import pytest

SCRIPTS = sorted((Path(__file__).resolve().parents[1] / "benchmarks").glob("*.py"))


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.stem)
def test_every_benchmark_imports(script, monkeypatch):
    monkeypatch.syspath_prepend(str(script.parent))  # as `python benchmarks/<script>.py` does: they share trial.py
    spec = importlib.util.spec_from_file_location(f"benchmark_{script.stem}", script)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert callable(module.main)


def test_the_benchmarks_are_found():
    assert {p.stem for p in SCRIPTS} >= {"control_loop", "trial", "sweep", "tactile", "compare", "qp", "kernels"}
