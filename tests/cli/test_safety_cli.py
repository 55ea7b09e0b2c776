"""Every command that writes --out checks it before any simulation starts: a folder holding anything
else, the current or home folder, a path through a file are one line and exit 2; nothing is lost."""

import pytest
import yaml
from click.testing import CliRunner

from weaver_sandbox.cli import main
from weaver_sandbox.io import outdir

COMMANDS = {
    "run": ["run", "flat", "--duration", "1"],
    "compare": ["compare", "flat", "--runs", "1", "--duration", "1"],
    "incline": ["incline", "--controllers", "position", "--angles", "10", "--static-angles", "20"],
    "reproduce": ["reproduce", "--max-duration", "1"],
    "analyze impedance": ["analyze", "impedance"],
    "analyze bridge": ["analyze", "bridge"],
}


@pytest.fixture
def nothing_runs(monkeypatch):
    """Any simulation or analysis started fails the test: a refusal must come first."""
    def forbidden(*args, **kwargs):
        raise AssertionError("a simulation started before --out was checked")

    from weaver_sandbox.core.analysis import summary
    from weaver_sandbox.studies import batch, runner
    from weaver_sandbox.studies.bridge import bench

    monkeypatch.setattr(runner, "run_scenario", forbidden)
    monkeypatch.setattr(batch, "run_many", forbidden)
    monkeypatch.setattr(summary, "analyse", forbidden)
    monkeypatch.setattr(bench, "run_bench", forbidden)


def _one_line_exit_2(res, *words):
    assert res.exit_code == 2, res.output
    lines = [line for line in res.output.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in res.output, res.output
    assert all(w in lines[0] for w in words), lines[0]


@pytest.mark.parametrize("command", COMMANDS)
def test_folder_with_user_files_is_refused_before_anything_runs(tmp_path, nothing_runs, command):
    mine = tmp_path / "myresults"
    (mine / "reproduce").mkdir(parents=True)
    (mine / "notes.txt").write_text("hi")
    (mine / "reproduce" / "report.md").write_text("12 minutes")
    for extra in ([], ["--overwrite"]):
        res = CliRunner().invoke(main, [*COMMANDS[command], "--out", str(mine), *extra])
        _one_line_exit_2(res, str(mine), "weaver never deletes")
    assert (mine / "notes.txt").read_text() == "hi" and (mine / "reproduce" / "report.md").read_text() == "12 minutes"


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("where", [".", "~", "notes.txt", "notes.txt/sub"])
def test_impossible_places_are_refused_up_front(tmp_path, monkeypatch, nothing_runs, command, where):
    monkeypatch.setenv("HOME", str(tmp_path))
    monkeypatch.chdir(tmp_path)
    (tmp_path / "notes.txt").write_text("hi")
    res = CliRunner().invoke(main, [*COMMANDS[command], "--out", where])
    _one_line_exit_2(res, f"--out {where}:")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


def test_sweep_refuses_a_foreign_folder_and_another_sweeps_folder(tmp_path, nothing_runs):
    sweep_file = tmp_path / "s.yaml"
    sweep_file.write_text(yaml.safe_dump({"name": "tiny", "base": "flat", "set": ["duration_s=1"],
                                          "grid": {"command.forward_mps": [0.05]}}))
    mine = tmp_path / "myresults"
    mine.mkdir()
    (mine / "notes.txt").write_text("hi")
    res = CliRunner().invoke(main, ["sweep", str(sweep_file), "--workers", "1", "--out", str(mine)])
    _one_line_exit_2(res, "not a weaver sweep folder")
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "design.json").write_text('{"sweep": "grid"}')
    res = CliRunner().invoke(main, ["sweep", str(sweep_file), "--workers", "1", "--out", str(tmp_path / "other")])
    _one_line_exit_2(res, "holds the sweep 'grid', not 'tiny'")
    assert (mine / "notes.txt").read_text() == "hi"


def test_run_replaces_its_own_result_only_with_overwrite(tmp_path):
    out = tmp_path / "flat"
    args = ["run", "flat", "--duration", "0.5", "--no-plots", "--out", str(out)]
    assert CliRunner().invoke(main, args).exit_code == 0
    first = (out / "metrics.json").read_text()
    assert set(outdir.read_marker(out)["files"]) == {"scenario.yaml", "series.csv", "metrics.json", "run.json"}
    _one_line_exit_2(CliRunner().invoke(main, args), "earlier weaver result", "--overwrite")
    res = CliRunner().invoke(main, [*args, "--overwrite", "--seed", "4"])
    assert res.exit_code == 0, res.output
    assert (out / "metrics.json").read_text() != first
    assert sorted(p.name for p in tmp_path.iterdir()) == ["flat"]  # no staging or set-aside folder left
