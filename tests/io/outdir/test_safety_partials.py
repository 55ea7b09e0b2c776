"""Staging folders left by a killed run: removed on the next run into the same parent when they are
provably the sandbox's and their process has ended, otherwise kept and reported (issue 15)."""

import json
import os
import signal
import socket
import subprocess
import sys
import time

import pytest
from click.testing import CliRunner

from weaver_sandbox.cli import main
from weaver_sandbox.io import outdir


def _partial(parent, name, owner):
    folder = parent / f".{name}.partial-abc123"
    folder.mkdir(parents=True)
    (folder / "metrics.json").write_text("{}")
    if owner is not None:
        (folder / outdir.OWNER).write_text(json.dumps(owner))
    return folder


def _ended_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_partial_of_an_ended_process_is_removed(tmp_path):
    owner = outdir.owner_record() | {"pid": _ended_pid()}
    stale = _partial(tmp_path, "run", owner)
    notes = outdir.clean_stale_partials(tmp_path)
    assert not stale.exists() and len(notes) == 1 and "removed" in notes[0]


def test_partial_of_a_running_process_is_kept_silently(tmp_path):
    live = _partial(tmp_path, "run", outdir.owner_record())
    assert outdir.clean_stale_partials(tmp_path) == [] and live.exists()


def test_partial_whose_pid_was_reused_is_removed(tmp_path):
    owner = outdir.owner_record()
    if owner["start_ticks"] is None:
        pytest.skip("no /proc start times here")
    stale = _partial(tmp_path, "run", owner | {"start_ticks": owner["start_ticks"] - 1})
    outdir.clean_stale_partials(tmp_path)
    assert not stale.exists()


@pytest.mark.parametrize("owner", [None, {"format": outdir.OWNER_FORMAT, "pid": 1, "host": "elsewhere"},
                                   {"format": "not ours", "pid": 1, "host": socket.gethostname()}])
def test_partial_not_provably_ours_is_kept_and_reported(tmp_path, owner):
    if owner is not None and owner["host"] != "elsewhere":
        owner = owner | {"pid": _ended_pid()}
    kept = _partial(tmp_path, "run", owner)
    notes = outdir.clean_stale_partials(tmp_path)
    assert kept.exists() and len(notes) == 1 and notes[0].startswith("kept")


def test_other_hidden_folders_are_left_alone(tmp_path):
    (tmp_path / ".git").mkdir()
    (tmp_path / ".notes.partial").mkdir()  # no suffix: not a staging folder's name
    assert outdir.clean_stale_partials(tmp_path) == []
    assert (tmp_path / ".git").exists() and (tmp_path / ".notes.partial").exists()


def _wait_for(predicate, timeout_s=300.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.1)
    return False


@pytest.mark.slow
def test_sigkilled_compare_leaves_a_partial_that_the_next_run_removes(tmp_path):
    cmd = [sys.executable, "-m", "weaver_sandbox", "compare", "flat", "--runs", "1", "--duration", "60",
           "--controllers", "position", "--workers", "1", "--no-plots", "--out", str(tmp_path / "cmp")]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        assert _wait_for(lambda: list(tmp_path.glob(f".cmp.partial-*/{outdir.OWNER}")))
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    assert proc.returncode == -signal.SIGKILL
    stale = next(tmp_path.glob(".cmp.partial-*"))
    res = CliRunner().invoke(main, ["analyze", "impedance", "--out", str(tmp_path / "imp")])
    assert res.exit_code == 0, res.output
    assert f"removed {stale}" in res.output and not stale.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["imp"]


def test_a_refused_folder_removes_nothing(tmp_path):
    stale = _partial(tmp_path, "x", outdir.owner_record() | {"pid": _ended_pid()})
    (tmp_path / "x").mkdir()
    (tmp_path / "x" / "notes.txt").write_text("hi")
    res = CliRunner().invoke(main, ["analyze", "impedance", "--out", str(tmp_path / "x")])
    assert res.exit_code == 2 and stale.exists() and os.listdir(tmp_path / "x") == ["notes.txt"]
