"""_kernels.c: the compiled module is built from the source next to it (each kernel is tested with the module whose
numpy it replaced: test_qp, test_compiler, test_constraints, test_tasks, test_geometry, test_tactile, test_contacts,
test_detection)."""

import hashlib
from pathlib import Path

from isot_cli import _kernels


def test_the_compiled_module_is_built_from_this_source():
    source = Path(_kernels.__file__).with_name("_kernels.c")
    assert _kernels.SOURCE_SHA256 == hashlib.sha256(source.read_bytes()).hexdigest(), (
        "isot_cli/_kernels.c changed since the module was built: pip install -e . (or scripts/bootstrap.sh)"
    )
