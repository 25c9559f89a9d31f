#!/usr/bin/env bash
# Install everything isot needs on a fresh Debian (as root), then run one job:
#   scripts/bootstrap.sh demo   -> the main job on the bundled defaults
#   scripts/bootstrap.sh test   -> lint (ruff), format check, types (mypy), then the whole test suite
# Extra arguments are passed on to the job. Safe to re-run: it installs only what is missing.
set -euo pipefail
cd "$(dirname "$0")/.."

job="${1:-demo}"
shift || true

# System libraries: open3d needs libusb and libgomp; headless rendering (MUJOCO_GL=egl) needs Mesa's EGL.
packages=(libusb-1.0-0 libgomp1 libegl1 libgl1 libegl-mesa0 libgl1-mesa-dri libgles2)
missing=()
for pkg in "${packages[@]}"; do
  dpkg -s "$pkg" >/dev/null 2>&1 || missing+=("$pkg")
done
python3 -c "import ensurepip, venv" >/dev/null 2>&1 || missing+=(python3-venv)
# The package compiles one C module (the control tick's QP solver): a C compiler and Python's headers.
command -v cc >/dev/null 2>&1 || missing+=(gcc libc6-dev)
python3 -c 'import os, sys, sysconfig; sys.exit(not os.path.isfile(os.path.join(sysconfig.get_paths()["include"], "Python.h")))' ||
  missing+=(python3-dev)
if ((${#missing[@]})); then
  echo "bootstrap: apt-get install ${missing[*]}" >&2
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

python3 -c 'import sys; sys.exit(sys.version_info < (3, 11))' || { echo "bootstrap: Python >= 3.11 needed" >&2; exit 1; }

# Virtual environment with the package (editable: the bundled robots/, scenes/, stacks/ are read in place; the C
# module is built in place, and rebuilt when its source changes).
stamp=".venv/.isot-installed-$(cat pyproject.toml setup.py isot_cli/_kernels.c | sha256sum | cut -c1-16)"
if [ ! -f "$stamp" ]; then
  [ -x .venv/bin/python ] || python3 -m venv .venv
  .venv/bin/python -m pip install --quiet --upgrade pip
  .venv/bin/python -m pip install --quiet -e ".[dev]"
  rm -f .venv/.isot-installed-*
  touch "$stamp"
fi

export MUJOCO_GL=egl PYOPENGL_PLATFORM=egl
case "$job" in
  demo)
    .venv/bin/isot validate
    .venv/bin/isot compare hhc-hrc "$@"
    ;;
  test)
    .venv/bin/ruff check .
    .venv/bin/ruff format --check .
    .venv/bin/mypy
    .venv/bin/python -m pytest "$@"
    ;;
  *)
    echo "usage: scripts/bootstrap.sh demo|test [args...]" >&2
    exit 2
    ;;
esac
