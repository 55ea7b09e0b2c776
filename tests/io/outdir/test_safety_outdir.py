"""The --out folder: nothing the sandbox did not write is ever deleted, and a folder that cannot be a
results folder is refused with one line before anything runs (issue 15)."""

import json
import os

import pytest

from weaver_sandbox.io import outdir
from weaver_sandbox.io.results import read_json_record, staged_directory


def _result(folder, files=None):
    """A completed sandbox result at ``folder`` (written through staged_directory, so it has a marker)."""
    with staged_directory(folder) as stage:
        for name, text in (files or {"metrics.json": "{}", "runs/a/series.csv": "t\n0\n"}).items():
            (stage / name).parent.mkdir(parents=True, exist_ok=True)
            (stage / name).write_text(text)
    return folder


def _refused(path, **kw):
    with pytest.raises(outdir.OutDirError) as err:
        outdir.check_out_dir(path, **kw)
    msg = str(err.value)
    assert "\n" not in msg and msg.startswith(f"--out {path}: ")
    return msg


def test_new_and_empty_folders_are_accepted(tmp_path):
    assert outdir.check_out_dir(tmp_path / "a" / "b") == tmp_path / "a" / "b"
    assert not (tmp_path / "a").exists()  # the check creates nothing
    (tmp_path / "empty").mkdir()
    assert outdir.check_out_dir(tmp_path / "empty") == tmp_path / "empty"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["empty"]  # no probe left behind


def test_folder_with_other_files_is_refused_even_with_overwrite(tmp_path):
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("hi")
    (tmp_path / "mine" / "reproduce").mkdir()
    (tmp_path / "mine" / "reproduce" / "report.md").write_text("12 minutes of work")
    for overwrite in (False, True):
        assert "notes.txt" in _refused(tmp_path / "mine", overwrite=overwrite)
    assert (tmp_path / "mine" / "notes.txt").read_text() == "hi"


def test_earlier_result_needs_overwrite(tmp_path):
    out = _result(tmp_path / "run")
    assert "--overwrite" in _refused(out)
    assert outdir.check_out_dir(out, overwrite=True) == out
    marker = json.loads((out / outdir.MARKER).read_text())
    assert marker["files"] == {"metrics.json": 2, "runs/a/series.csv": 4}


def test_result_with_added_or_changed_file_is_not_replaced(tmp_path):
    out = _result(tmp_path / "run")
    (out / "runs" / "notes.txt").write_text("mine")
    assert "runs/notes.txt" in _refused(out, overwrite=True)
    (out / "runs" / "notes.txt").unlink()
    (out / "metrics.json").write_text('{"edited": true}')
    assert "metrics.json was changed" in _refused(out, overwrite=True)


def test_result_without_marker_is_refused(tmp_path):
    (tmp_path / "old").mkdir()
    (tmp_path / "old" / "metrics.json").write_text("{}")
    assert "is not a weaver result" in _refused(tmp_path / "old", overwrite=True)


@pytest.mark.parametrize("where", [".", "..", "~", "home", "/"])
def test_current_home_and_folders_above_are_refused(tmp_path, monkeypatch, where):
    home = tmp_path / "home"
    (home / "work").mkdir(parents=True)
    monkeypatch.setenv("HOME", str(home))
    monkeypatch.chdir(home / "work")
    path = str(home) if where == "home" else where
    msg = _refused(path, overwrite=True)
    assert "current folder" in msg or "home folder" in msg


def test_path_through_a_file_and_an_existing_file_are_refused(tmp_path):
    (tmp_path / "notes.txt").write_text("hi")
    assert "is a file" in _refused(tmp_path / "notes.txt" / "sub")
    assert "is a file" in _refused(tmp_path / "notes.txt")
    assert (tmp_path / "notes.txt").read_text() == "hi"


def test_unwritable_parent_is_refused(tmp_path):
    if os.path.isdir("/proc/self"):  # procfs: nobody, not even root, can make a folder there
        assert "cannot write in /proc" in _refused("/proc/weaver-results")
    if os.geteuid() != 0:
        locked = tmp_path / "locked"
        locked.mkdir(mode=0o555)
        assert "cannot write" in _refused(locked / "out")


def test_symlink_is_refused(tmp_path):
    (tmp_path / "real").mkdir()
    (tmp_path / "link").symlink_to(tmp_path / "real")
    assert "symbolic link" in _refused(tmp_path / "link")


def test_staged_directory_never_replaces_foreign_content_and_keeps_the_new_results(tmp_path):
    out = tmp_path / "run"
    with pytest.raises(outdir.OutDirError) as err, staged_directory(out) as stage:
        (stage / "metrics.json").write_text("{}")
        out.mkdir()
        (out / "notes.txt").write_text("written meanwhile")
    assert (out / "notes.txt").read_text() == "written meanwhile"
    kept = [p for p in tmp_path.iterdir() if p.name.startswith(".run.partial-")]
    assert len(kept) == 1 and str(kept[0]) in str(err.value)
    assert (kept[0] / "metrics.json").is_file() and not (kept[0] / outdir.OWNER).exists()  # never auto-removed
    assert "kept" in outdir.clean_stale_partials(tmp_path)[0]
    assert kept[0].exists()


def test_sweep_folder_accepts_its_own_sweep_only(tmp_path):
    out = tmp_path / "sw"
    assert outdir.check_sweep_dir(out, "grid") == out
    out.mkdir()
    (out / "runs").mkdir()
    assert outdir.check_sweep_dir(out, "grid") == out  # an empty runs/ left by an early interruption
    (out / "design.json").write_text(json.dumps({"sweep": "grid", "runs": []}))
    (out / "notes.txt").write_text("mine")  # a sweep only adds its own files: a note beside them is safe
    assert outdir.check_sweep_dir(out, "grid") == out
    with pytest.raises(outdir.OutDirError, match="holds the sweep 'grid', not 'other'"):
        outdir.check_sweep_dir(out, "other")
    (tmp_path / "foreign").mkdir()
    (tmp_path / "foreign" / "notes.txt").write_text("hi")
    with pytest.raises(outdir.OutDirError, match="not a weaver sweep folder"):
        outdir.check_sweep_dir(tmp_path / "foreign", "grid")
    with pytest.raises(outdir.OutDirError, match="current folder"):
        outdir.check_sweep_dir(".", "grid")


@pytest.mark.parametrize("text", ['{"run_id": "a", "status": "comp', "[1, 2]", "", '{"other": 1}', "\xff"])
def test_truncated_corrupt_or_foreign_record_reads_as_none(tmp_path, text):
    p = tmp_path / "r.json"
    p.write_bytes(text.encode("latin-1"))
    assert read_json_record(p, require=("run_id", "status", "metrics")) is None


def test_complete_record_is_read(tmp_path):
    p = tmp_path / "r.json"
    p.write_text('{"run_id": "a", "status": "completed", "metrics": {}}')
    assert read_json_record(p, require=("run_id", "status", "metrics"))["status"] == "completed"
    assert read_json_record(tmp_path / "missing.json") is None


def test_folder_holding_sandbox_results_is_not_itself_replaceable(tmp_path):
    """`--out results` where results/ holds earlier runs (each with its marker): refused, even with --overwrite."""
    _result(tmp_path / "results" / "run" / "flat")
    _result(tmp_path / "results" / "reproduce")
    assert "is not a weaver result" in _refused(tmp_path / "results", overwrite=True)
    assert (tmp_path / "results" / "reproduce" / "metrics.json").is_file()
