"""The test suite keeps its own layout rule (D-130, tests/README.md): a test file sits in the folder of the
package it tests (or in tests/repo/), basenames are unique, and no test file imports another one."""

from __future__ import annotations

import ast
from pathlib import Path

from support.paths import PACKAGE_DIR, REPO_ROOT

TESTS = REPO_ROOT / "tests"
#: Folders of tests/ that mirror no package folder.
OWN_FOLDERS = {"repo"}


def suite_modules() -> list[Path]:
    """Every test module of the suite (tests/**/test_*.py)."""
    return sorted(TESTS.rglob("test_*.py"))


def test_every_test_file_sits_in_a_package_folder_or_in_repo() -> None:
    misplaced = []
    for path in suite_modules():
        folder = path.parent.relative_to(TESTS)
        if folder.parts[:1] and folder.parts[0] in OWN_FOLDERS:
            continue
        if not folder.parts or not (PACKAGE_DIR / folder).is_dir():
            misplaced.append(str(path.relative_to(REPO_ROOT)))
    assert not misplaced, f"not in a folder that mirrors weaver_sandbox/ (nor in tests/repo/): {misplaced}"


def test_basenames_are_unique() -> None:
    seen: dict[str, str] = {}
    clashes = []
    for path in suite_modules():
        where = str(path.relative_to(REPO_ROOT))
        if path.name in seen:
            clashes.append(f"{seen[path.name]} and {where}")
        seen[path.name] = where
    assert not clashes, f"same basename twice (the test folders are not packages): {clashes}"


def test_no_test_file_imports_another() -> None:
    found = []
    for path in [*suite_modules(), *sorted((TESTS / "support").glob("*.py"))]:
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                [node.module or ""] if isinstance(node, ast.ImportFrom) else []
            found += [f"{path.relative_to(REPO_ROOT)}: {n}" for n in names
                      if n.split(".")[0] == "tests" or n.split(".")[-1].startswith("test_")]
    assert not found, f"import shared helpers from tests/support/ instead: {found}"
