"""The one check of a single output file (io/outfile.py), used by --video, urdf --out, --record and --link."""

import os

import pytest

from weaver_sandbox.io.outfile import file_problem


def test_a_new_file_in_an_ordinary_folder_may_be_written_and_no_probe_is_left(tmp_path):
    assert file_problem(tmp_path / "new.bin", overwrite=False) is None
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("case, words", [
    ("existing", "exists; pass --overwrite"),
    ("folder", "not a regular file"),
    ("missing parent", "does not exist; create it first"),
    ("parent is a file", "is not a folder"),
    ("long name", "file name is too long"),
    ("system folder", "a system folder of pseudo files"),
])
def test_each_refusal_is_named(tmp_path, case, words):
    (tmp_path / "existing").write_text("mine")
    (tmp_path / "folder").mkdir()
    path = {"existing": tmp_path / "existing", "folder": tmp_path / "folder",
            "missing parent": tmp_path / "nodir" / "x", "parent is a file": tmp_path / "existing" / "x",
            "long name": tmp_path / ("a" * 300), "system folder": "/proc/x.bin"}[case]
    problem = file_problem(path, overwrite=False)
    assert problem is not None and words in problem, problem
    assert (tmp_path / "existing").read_text() == "mine"


def test_overwrite_allows_an_existing_file_but_never_a_folder(tmp_path):
    (tmp_path / "f").write_text("old")
    (tmp_path / "d").mkdir()
    assert file_problem(tmp_path / "f", overwrite=True) is None
    assert "not a regular file" in file_problem(tmp_path / "d", overwrite=True)
