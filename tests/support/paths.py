"""Where the repository is, for tests that read its files (README, docs, scenarios, tutorials, urdf, sweeps)."""

from pathlib import Path

#: The repository's top folder (holds pyproject.toml), however deep the test file that asks.
REPO_ROOT = Path(__file__).resolve().parents[2]
#: The package's source folder.
PACKAGE_DIR = REPO_ROOT / "weaver_sandbox"

assert (REPO_ROOT / "pyproject.toml").is_file(), f"tests/support/paths.py: no pyproject.toml in {REPO_ROOT}"
