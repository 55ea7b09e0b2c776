"""What a killed or interrupted weaver leaves, and the next run (issue 15): corrupt or half-written
sweep files, a sweep folder another live weaver holds, a replace cut short between its two renames.
The leftovers are built by hand: the exact states between two renames cannot be hit by a timed kill."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from weaver_sandbox.io import outdir

# ------------------------------------------------------------------------------ corrupt and half-written files

SMALL = {"name": "small", "base": "flat", "set": ["duration_s=0.5"], "grid": {"command.forward_mps": [0.02, 0.04]},
         "metrics": ["cot", "distance_m"]}


def small_sweep(tmp_path):
    from weaver_sandbox.studies import sweep as sw

    path = tmp_path / "small.yaml"
    path.write_text(yaml.safe_dump(SMALL))
    return sw.load_sweep(path)


def ended_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


@pytest.mark.parametrize("damage", ["{\"run_id\": \"", "[1, 2]", "{}", "garbage", "METRICS_NOT_A_MAPPING"])
def test_a_corrupt_run_file_is_reported_in_one_line_and_run_again(tmp_path, damage):
    """Before: a record whose metrics were not a mapping counted as done and broke aggregation on every
    rerun; truncated ones ran again silently."""
    from weaver_sandbox.studies import sweep as sw

    s = small_sweep(tmp_path)
    out = tmp_path / "out"
    assert sw.run_sweep(s, out, workers=1, plots=False).complete
    victim = sorted((out / "runs").glob("*.json"))[0]
    if damage == "METRICS_NOT_A_MAPPING":
        damage = victim.read_text().replace('"metrics": {', '"metrics": "x", "was": {')
    victim.write_text(damage)
    lines = []
    again = sw.run_sweep(s, out, workers=1, plots=False, report=lines.append)
    assert again.complete and (again.ran, again.skipped) == (1, 1)
    assert len(lines) == 1 and victim.name in lines[0] and "run again" in lines[0], lines
    assert isinstance(sw.load_records(s, out)[victim.stem]["metrics"], dict)


def test_half_written_files_of_a_killed_sweep_are_removed_on_the_next_run(tmp_path):
    from weaver_sandbox.studies import sweep as sw

    s = small_sweep(tmp_path)
    out = tmp_path / "out"
    sw.run_sweep(s, out, workers=1, plots=False, stop_after=1)
    leftovers = [out / ".sweep.csv.abc123.tmp", out / "runs" / ".0123abcd.json.xyz789.tmp"]
    for p in leftovers:
        p.write_text("half")
    (out / outdir.OWNER).write_text(json.dumps(outdir.owner_record() | {"pid": ended_pid()}))
    lines = []
    assert sw.run_sweep(s, out, workers=1, plots=False, report=lines.append).complete
    assert not any(p.exists() for p in leftovers) and not (out / outdir.OWNER).exists()
    assert len(lines) == 1 and lines[0].startswith("removed 2 half-written"), lines


def test_a_sweep_folder_held_by_a_live_weaver_is_refused(tmp_path):
    from click.testing import CliRunner

    from weaver_sandbox.cli import main

    out = tmp_path / "out"
    out.mkdir()
    holder = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        owner = outdir.owner_record() | {"pid": holder.pid, "start_ticks": outdir.start_ticks(holder.pid)}
        (out / outdir.OWNER).write_text(json.dumps(owner))
        path = tmp_path / "small.yaml"
        path.write_text(yaml.safe_dump(SMALL))
        res = CliRunner().invoke(main, ["sweep", str(path), "--workers", "1", "--out", str(out)])
    finally:
        holder.kill()
        holder.wait()
    assert res.exit_code == 2 and f"being written by weaver pid {holder.pid}" in res.output, res.output
    assert len(res.output.strip().splitlines()) == 1


# ------------------------------------------------------------------------------ a replace cut short by SIGKILL


def dead_owner(folder: Path) -> None:
    (folder / outdir.OWNER).write_text(json.dumps(outdir.owner_record() | {"pid": ended_pid()}))


def earlier_result(folder: Path) -> None:
    folder.mkdir(parents=True)
    (folder / "metrics.json").write_text("{}")
    (folder / outdir.MARKER).write_text(json.dumps(outdir.marker_record(folder)))


def test_killed_between_the_two_renames_puts_the_earlier_result_back(tmp_path):
    """Before: the earlier result sat in .X.old-* (no X at all) and was only ever reported."""
    old = tmp_path / ".X.old-abc123"
    old.mkdir()
    dead_owner(old)
    earlier_result(old / "X")
    notes = outdir.clean_stale_partials(tmp_path)
    assert len(notes) == 1 and notes[0].startswith(f"restored {tmp_path / 'X'}"), notes
    assert os.listdir(tmp_path) == ["X"] and (tmp_path / "X" / "metrics.json").exists()


def test_killed_after_the_replace_removes_the_set_aside_earlier_result(tmp_path):
    old = tmp_path / ".X.old-abc123"
    old.mkdir()
    dead_owner(old)
    earlier_result(old / "X")
    earlier_result(tmp_path / "X")  # the new result is in place
    notes = outdir.clean_stale_partials(tmp_path)
    assert len(notes) == 1 and notes[0].startswith("removed"), notes
    assert os.listdir(tmp_path) == ["X"]


@pytest.mark.parametrize("kind", ["partial", "old"])
def test_an_empty_folder_left_before_its_owner_record_is_removed(tmp_path, kind):
    (tmp_path / f".X.{kind}-abc123").mkdir()
    notes = outdir.clean_stale_partials(tmp_path)
    assert len(notes) == 1 and notes[0].startswith("removed") and os.listdir(tmp_path) == []


def test_a_complete_result_whose_rename_was_cut_short_is_kept_and_named(tmp_path):
    stage = tmp_path / ".X.partial-abc123"
    earlier_result(stage)
    notes = outdir.clean_stale_partials(tmp_path)
    assert len(notes) == 1 and notes[0].startswith("kept") and "complete result" in notes[0] and stage.exists()


def test_replacing_an_earlier_result_leaves_only_the_new_one(tmp_path):
    from weaver_sandbox.io.results import staged_directory

    earlier_result(tmp_path / "X")
    with staged_directory(tmp_path / "X") as stage:
        (stage / "new.txt").write_text("new")
    assert os.listdir(tmp_path) == ["X"] and (tmp_path / "X" / "new.txt").exists()
    assert not (tmp_path / "X" / "metrics.json").exists()
