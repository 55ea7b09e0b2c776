"""The type check (D-140): ``mypy`` over ``weaver_sandbox`` with the ``[tool.mypy]`` settings of
pyproject.toml reports no error, and ``.ci/run`` runs it under ``set -e`` before the tests, so a type
error fails CI. ``.ci/run`` runs ``mypy`` itself (warming its cache); this test makes ``pytest`` fail
the same way.
"""

import shutil
import subprocess

import pytest

from support.paths import REPO_ROOT as ROOT


def test_mypy_reports_no_error():
    exe = shutil.which("mypy")
    if exe is None:
        pytest.skip("mypy is not installed (pip install -e '.[test]')")
    out = subprocess.run([exe], cwd=ROOT, capture_output=True, text=True)
    assert out.returncode == 0, out.stdout[-4000:] + out.stderr[-2000:]
    assert out.stdout.startswith("Success: no issues found"), out.stdout[-2000:]


def test_ci_runs_mypy_and_stops_on_its_failure():
    lines = [line.split("#")[0].strip() for line in (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()]
    assert "set -euo pipefail" in lines
    commands = [line for line in lines if line]
    assert "mypy" in commands, "`.ci/run` must run mypy (the [tool.mypy] settings)"
    assert commands.index("set -euo pipefail") < commands.index("mypy") < commands.index("python -m pytest -q")
