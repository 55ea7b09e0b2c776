"""Every tutorial runs headless, finishes, and writes the figures it promises.

A tutorial declares its output folder in a module-level ``OUT_DIR`` default and accepts
``--out DIR``; it must write at least one PNG there. A tutorial whose text offers ``--quick`` (every
step with fewer seeds and shorter runs) runs with it: the test checks the steps, not the numbers.
"""

import os
import subprocess
import sys

import pytest

from support.paths import REPO_ROOT

TUTORIALS = sorted((REPO_ROOT / "tutorials").glob("[0-9][0-9]_*.py"))
QUICK = {p.stem for p in TUTORIALS if '"--quick"' in p.read_text()}  # add_argument("--quick", ...)
REALTIME = {"09_hardware_dry_run"}  # drives an emulated servo bus paced by the wall clock
PARAMS = [pytest.param(p, id=p.stem, marks=[pytest.mark.realtime] if p.stem in REALTIME else []) for p in TUTORIALS]


@pytest.mark.slow
@pytest.mark.parametrize("script", PARAMS)
def test_tutorial_runs_headless(script, tmp_path):
    env = {**os.environ, "MPLBACKEND": "Agg"}
    args = [sys.executable, str(script), "--out", str(tmp_path)] + (["--quick"] if script.stem in QUICK else [])
    proc = subprocess.run(args, env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    pngs = list(tmp_path.rglob("*.png"))
    assert pngs, f"{script.name} wrote no PNG into {tmp_path}"
