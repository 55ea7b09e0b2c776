"""A built wheel is a complete install (issue 28 item 5): it carries the built-in scenarios, the URDF, the
example sweeps and the default hardware config as package data, and ``weaver run flat`` works from any
folder. The wheel is built from a copy of the sources in a temporary folder (nothing is written into the
checkout) and installed without dependencies into a venv that sees this interpreter's packages."""

from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import sys
import venv
import zipfile
from pathlib import Path

import pytest

from support.paths import REPO_ROOT

SOURCES = ("weaver_sandbox", "scenarios", "urdf", "sweeps", "setup.py", "pyproject.toml", "README.md")
IGNORE = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info")


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    src = tmp_path_factory.mktemp("src")
    for name in SOURCES:
        origin = REPO_ROOT / name
        if origin.is_dir():
            shutil.copytree(origin, src / name, ignore=IGNORE)
        else:
            shutil.copy2(origin, src / name)
    out = tmp_path_factory.mktemp("dist")
    proc = subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(out), str(src)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    (whl,) = out.glob("weaver_sandbox-*.whl")
    return whl


def test_the_wheel_carries_the_data_files(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    for folder, suffix in (("scenarios", ".yaml"), ("urdf", ".urdf"), ("sweeps", ".yaml")):
        expected = {f"weaver_sandbox/assets/{folder}/{p.name}" for p in (REPO_ROOT / folder).glob(f"*{suffix}")}
        assert expected and expected <= names, sorted(expected - names)
    assert {"weaver_sandbox/hardware/weaver.yaml", "weaver_sandbox/py.typed"} <= names
    viewer = REPO_ROOT / "weaver_sandbox" / "viz" / "viewer_assets"
    assets = {f"weaver_sandbox/viz/viewer_assets/{p.name}" for p in viewer.iterdir()}
    assert assets and assets <= names, sorted(assets - names)


def test_weaver_run_flat_from_another_folder_after_a_wheel_install(wheel, tmp_path):
    env_dir = tmp_path / "venv"
    venv.create(env_dir, system_site_packages=True, with_pip=False)
    python = env_dir / "bin" / "python"
    clean = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}  # nothing points at the checkout
    # --ignore-installed: the checkout's own (editable) install is visible through the system site and
    # would count as "already satisfied"; it is left as it is.
    subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "-q", "--no-deps",
                    "--ignore-installed", str(wheel)], env=clean, check=True, capture_output=True, timeout=300)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    where = subprocess.run([str(python), "-c", "import weaver_sandbox.assets as a; print(a.SCENARIO_DIR)"],
                           cwd=elsewhere, env=clean, capture_output=True, text=True, check=True).stdout.strip()
    assert Path(where).is_relative_to(env_dir), where  # the installed copy, not the checkout
    run = subprocess.run([str(env_dir / "bin" / "weaver"), "run", "flat", "--duration", "1", "--out", "r"],
                         cwd=elsewhere, env=clean, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stdout[-1000:] + run.stderr[-1000:]
    assert (elsewhere / "r" / "metrics.json").is_file() and "flat [completed]" in run.stdout
    if importlib.util.find_spec("gymnasium") is not None:  # the gym extra: gym.make imports the installed env
        make = ("import gymnasium as gym; e = gym.make('weaver_sandbox.envs:weaver/Hexapod-v0', max_episode_s=0.2); "
                "o, _ = e.reset(seed=0); e.step(e.action_space.sample()); print(o.shape)")
        out = subprocess.run([str(python), "-c", make], cwd=elsewhere, env=clean, capture_output=True, text=True,
                             timeout=300)
        assert out.returncode == 0 and out.stdout.strip() == "(98,)", out.stderr[-2000:]
