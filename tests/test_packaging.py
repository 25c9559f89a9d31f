"""The wheel: the bundled library and the trained datasets ship inside the package; no tests package."""

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

from isot_cli import constants as C

ROOT = Path(__file__).resolve().parent.parent
#: What a wheel is built from (a copy, so that the build leaves no build/ nor egg-info in the working tree).
SOURCES = (
    "pyproject.toml",
    "setup.py",
    "MANIFEST.in",
    "README.md",
    "LICENSE",
    "isot_cli",
    "robots",
    "scenes",
    "stacks",
    "tasks",
    "tests",
)


def test_library_is_found_in_a_checkout():
    assert C.LIBRARY_DIR == ROOT and (C.STACKS_DIR / "pregrasp.yaml").is_file() and C.PANDA_XML.is_file()
    assert not C.REPORTS_DIR.is_absolute()  # outputs go under the current directory


def test_wheel_ships_the_library_and_datasets_and_no_tests(tmp_path):
    source = tmp_path / "src"
    source.mkdir()
    for name in SOURCES:
        if (ROOT / name).is_dir():
            shutil.copytree(ROOT / name, source / name, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            shutil.copy2(ROOT / name, source / name)
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            str(source),
            "-w",
            str(tmp_path / "dist"),
            "--no-deps",
            "--no-build-isolation",
            "-q",
        ],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stderr
    wheel = next((tmp_path / "dist").glob("isot-*.whl"))
    names = set(zipfile.ZipFile(wheel).namelist())
    library = {
        f"isot_cli/library/{p.relative_to(ROOT)}"
        for folder in ("robots", "scenes", "stacks", "tasks")
        for p in (ROOT / folder).rglob("*")
        if p.suffix in (".xml", ".yaml")
    }
    assert library and library <= names
    assert "isot_cli/library/tasks/protocol.yaml" in names and "isot_cli/library/robots/panda/panda.xml" in names
    data = {
        f"isot_cli/perception/data/{p.name}"
        for p in (ROOT / "isot_cli/perception/data").iterdir()
        if p.suffix in (".npz", ".json", ".png")
    }
    assert data and data <= names
    assert "isot_cli/cli/init.py" in names and "isot_cli/config/references.py" in names
    assert not any(name.startswith(("tests/", "benchmarks/")) for name in names)
    assert any(name.endswith(".dist-info/licenses/LICENSE") for name in names)
