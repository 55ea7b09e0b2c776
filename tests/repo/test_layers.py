"""The layer rule of ARCHITECTURE.md, checked by the import-linter contracts in pyproject.toml.

This replaces the earlier clean-interpreter check (which saw only the imports executed at import time):
grimp reads every import statement, those inside functions too, and follows chains through other
modules, so a lazy upward import (e.g. a backend calling the config reader) breaks a contract as well.
``.ci/run`` runs ``lint-imports`` itself; this test makes ``pytest`` fail the same way.
"""

import shutil
import subprocess

import pytest

from support.paths import REPO_ROOT


def test_import_contracts_are_kept():
    exe = shutil.which("lint-imports")
    if exe is None:
        pytest.skip("import-linter is not installed (pip install -e '.[test]')")
    out = subprocess.run([exe, "--no-cache"], cwd=REPO_ROOT, capture_output=True, text=True)
    assert out.returncode == 0, out.stdout[-4000:] + out.stderr[-2000:]
    assert "BROKEN" not in out.stdout
