"""Repetition counts are bounded before anything is planned: --runs / --reps beyond MAX_REPEATS (or below
their minimum) are one line and exit 2 at once. Before: `compare --runs 99999999999999999999` planned
for minutes without a line (killed at 120 s), `--runs 1000000` started two million runs."""

import time

import pytest
from click.testing import CliRunner

from weaver_sandbox.cli import main
from weaver_sandbox.studies.batch.spec import MAX_REPEATS


@pytest.mark.parametrize("args, option", [
    (["compare", "flat", "--duration", "0.5", "--no-plots", "--runs", "99999999999999999999"], "--runs"),
    (["compare", "flat", "--duration", "0.5", "--no-plots", "--runs", str(MAX_REPEATS + 1)], "--runs"),
    (["compare", "flat", "--duration", "0.5", "--no-plots", "--runs", "0"], "--runs"),
    (["reproduce", "--max-duration", "0.5", "--runs", "99999999999999999999"], "--runs"),
    (["converge", "--quick", "--reps", "99999999999999999999"], "--reps"),
    (["converge", "--quick", "--reps", "1"], "--reps"),
])
def test_repetition_counts_out_of_range_are_one_line_and_exit_2_at_once(tmp_path, args, option):
    out = tmp_path / "out"
    t = time.monotonic()
    res = CliRunner().invoke(main, [*args, "--out", str(out)])
    lines = [line for line in res.output.splitlines() if line.strip()]
    assert res.exit_code == 2 and len(lines) == 1, res.output
    assert f"{option} must be" in lines[0] and str(MAX_REPEATS) in lines[0] and len(lines[0]) < 200, lines[0]
    assert time.monotonic() - t < 60 and not out.exists()


def test_an_error_line_about_a_path_of_thousands_of_characters_stays_short(tmp_path):
    """Before: a 250-level --out path gave a 5309-character error line."""
    deep = tmp_path.joinpath(*(["b" * 20] * 250))
    res = CliRunner().invoke(main, ["run", "flat", "--duration", "0.5", "--no-plots", "--out", str(deep)])
    lines = [line for line in res.output.splitlines() if line.strip()]
    assert res.exit_code == 2 and len(lines) == 1 and len(lines[0]) <= 1010 and "..." in lines[0], res.output


def test_incline_refuses_a_set_of_the_angle_it_sweeps(tmp_path):
    """Before: `--set terrain.angle_deg=5` silently replaced every angle (progress said 10 and 20 deg,
    the table reported 5 deg for both)."""
    res = CliRunner().invoke(main, ["incline", "--angles", "10", "--static-angles", "20", "--set",
                                    " terrain.angle_deg = 5", "--out", str(tmp_path / "out")])
    lines = [line for line in res.output.splitlines() if line.strip()]
    assert res.exit_code == 2 and len(lines) == 1 and "incline sets terrain.angle_deg itself" in lines[0], res.output
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("command", [["run", "flat", "--duration", "0.5"], ["compare", "flat"], ["sweep", "SWEEP"]])
def test_an_empty_out_is_refused_not_read_as_the_default(tmp_path, monkeypatch, command):
    """Before: `weaver run flat --out ''` (an unset shell variable) wrote into results/run/flat."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "s.yaml").write_text("base: flat\nset: [duration_s=0.5]\n")
    args = [str(tmp_path / "s.yaml") if a == "SWEEP" else a for a in command]
    res = CliRunner().invoke(main, [*args, "--out", ""])
    assert res.exit_code == 2 and "--out is empty" in res.output, res.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.yaml"]
