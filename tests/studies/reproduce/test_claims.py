"""One source of truth for the paper's claims: README table <- committed records <- the checks' code,
plus the verdict rules (tolerances, on-terrain runs) and the small CLI findings of issue 14."""

from __future__ import annotations

import json
import re
from types import SimpleNamespace

import numpy as np
import pytest
from click.testing import CliRunner

from weaver_sandbox.cli import COMMANDS, main
from weaver_sandbox.cli.common import UserInputError
from weaver_sandbox.cli.options import leg_and_posture
from weaver_sandbox.cli.progress import run_name
from weaver_sandbox.cli.reproduce import echo_claims
from weaver_sandbox.studies.experiments.incline_report import point_label
from weaver_sandbox.studies.reproduce import readme
from weaver_sandbox.studies.reproduce.analysis import LEFT_TERRAIN, on_terrain_series
from weaver_sandbox.studies.reproduce.claims import direction_checks
from weaver_sandbox.studies.reproduce.verdicts import NO, NOT_TESTED, PARTLY, VERDICTS, YES, graded

from support.paths import REPO_ROOT

# --- README <- records <- checks ---------------------------------------------------------------------


def test_readme_block_is_what_the_generator_makes_of_the_committed_records():
    text = (REPO_ROOT / "README.md").read_text()
    assert text.count(readme.BEGIN) == 1 and text.count(readme.END) == 1
    assert readme.replace_block(text, readme.readme_block(readme.load_records(REPO_ROOT))) == text, \
        "README.md's reproduction table is stale: run `weaver readme`"


@pytest.mark.parametrize("mode", readme.MODES)
def test_committed_record_verdicts_are_the_checks_of_its_own_numbers(mode):
    path = readme.record_path(mode, REPO_ROOT)
    if not path.is_file():
        pytest.skip(f"no {mode} record committed")
    rec = json.loads(path.read_text())
    assert rec["commit"], "a record names the commit it came from"
    assert not rec["config"].get("max_duration_s"), "a smoke run is not a record"
    assert direction_checks(rec) == rec["checks"], "checks changed since the record: re-run and re-record"
    block = readme.readme_block({mode: rec})
    rows = [line for line in block.splitlines() if line.startswith("| ") and not line.startswith("| paper's")]
    assert [r.split(" | ")[3].strip("* ") for r in rows] == [c["verdict"] for c in rec["checks"]]


def test_readme_generator_round_trip(tmp_path):
    rec = {"n_runs": 3, "wall_time_s": 12.0, "commit": "0123456789abcdef", "config": {"root_seed": 0, "full": False},
           "checks": [{"claim": "c1", "paper": "p", "sandbox": "s", "verdict": NO, "tolerance": "t"},
                      {"claim": "c2", "paper": "p", "sandbox": "s", "verdict": YES, "tolerance": "t"}]}
    (tmp_path / "README.md").write_text(f"intro\n\n{readme.BEGIN}\nstale table\n{readme.END}\n\nafter\n")
    path = readme.write_record(rec, tmp_path)
    assert path == tmp_path / "docs/reproduction/quick/reproduce.json"
    assert readme.update_readme(root=tmp_path) is True and readme.update_readme(root=tmp_path) is False
    text = (tmp_path / "README.md").read_text()
    assert text.startswith("intro\n\n") and text.endswith("\n\nafter\n") and "stale table" not in text
    assert "| c1 | p | s | **no** | t |" in text and "| c2 | p | s | yes | t |" in text and "`0123456789ab`" in text
    with pytest.raises(readme.ReadmeError, match="smoke"):
        readme.write_record({**rec, "config": {"full": True, "max_duration_s": 1.0}}, tmp_path)
    with pytest.raises(readme.ReadmeError, match="no generated block"):
        readme.replace_block("no markers", "x")


def test_readme_check_command_exit_codes(tmp_path):
    bad = tmp_path / "README.md"
    bad.write_text(f"{readme.BEGIN}\nstale\n{readme.END}\n")
    res = CliRunner().invoke(main, ["readme", "--check", "--readme", str(bad)])
    assert res.exit_code == 1 and "differs" in res.output
    res = CliRunner().invoke(main, ["readme", "--check", "--readme", str(REPO_ROOT / "README.md")])
    assert res.exit_code == 0, res.output


# --- verdict rules -----------------------------------------------------------------------------------


def test_graded_verdicts():
    assert graded(True, True) == YES and graded(True, False) == PARTLY
    assert graded(False, True, some=True) == PARTLY and graded(False, True) == NO
    assert set(VERDICTS) == {YES, PARTLY, NO, NOT_TESTED}


def _rec(status, n=10, mask=None):
    series = {"t_s": np.arange(n) * 0.1, "body_pos_m": np.zeros((n, 3)), "body_rpy_rad": np.zeros((n, 3))}
    if mask is not None:
        series["on_terrain"] = np.asarray(mask, dtype=bool)
    return SimpleNamespace(status=status, series=series)


def test_on_terrain_series_drops_runs_or_ticks_off_the_terrain():
    assert len(on_terrain_series(_rec("goal_reached"))["t_s"]) == 10
    assert on_terrain_series(_rec(LEFT_TERRAIN)) is None  # left, and the record cannot say when
    cut = on_terrain_series(_rec(LEFT_TERRAIN, mask=[True] * 6 + [False] * 4))
    assert len(cut["t_s"]) == 6 and cut["body_pos_m"].shape == (6, 3)


def _testbed_analysis(runs, s_pair, s_all, red=54.0):
    from weaver_sandbox.studies.reproduce.claims import testbed_checks

    tb = {"impedance_runs": sum(r["controller"] != "position" for r in runs), "runs": runs,
          "paired_impedance_runs": 1, "on_terrain_impedance_runs": 2,
          "cot_whole": {"impedance + inclination": {"mean": 20.0}},
          "variance_reduction_pct": {"B-D": s_pair, "A": s_pair},
          "variance_reduction_all_pct": {"B-D": s_all, "A": s_all}, "cot_reduction_A_pct": red}
    return {c["id"]: c for c in testbed_checks(tb)}


def _run(controller, status, tag="testbed", cot=20.0):
    return {"controller": controller, "status": status, "tag": tag, "end_x_m": 1.0, "cot": cot,
            "on_terrain": status != LEFT_TERRAIN, "seed": 1, "torque_limit_hit_fraction": 0.0}


def test_testbed_verdicts_count_only_runs_on_the_terrain_and_need_the_tolerance():
    imp = "impedance + inclination"
    runs = [_run(imp, "goal_reached"), _run(imp, LEFT_TERRAIN), _run("position", LEFT_TERRAIN),
            _run("position", "stuck", "testbed:repositioned")]
    c = _testbed_analysis(runs, {"s_roll_pct": 99.0, "s_pitch_pct": 98.0}, {"s_roll_pct": 40.0, "s_pitch_pct": -1.0})
    assert c["imp_testbed_end"]["verdict"] == PARTLY and "1 left the terrain" in c["imp_testbed_end"]["sandbox"]
    assert c["pos_testbed_stuck"]["verdict"] == YES and "not counted" in c["pos_testbed_stuck"]["sandbox"]
    assert c["s_bd"]["verdict"] == PARTLY  # 99/98 on one paired run is not 'yes' while the pooled 40/-1 is off
    c = _testbed_analysis(runs[:1] + runs[3:], {"s_roll_pct": 80.0, "s_pitch_pct": 70.0},
                          {"s_roll_pct": 90.0, "s_pitch_pct": 80.0})
    assert c["imp_testbed_end"]["verdict"] == YES and c["s_bd"]["verdict"] == YES
    c = _testbed_analysis(runs, {"s_roll_pct": -5.0, "s_pitch_pct": -3.0}, {"s_roll_pct": -1.0, "s_pitch_pct": -2.0})
    assert c["s_bd"]["verdict"] == NO
    c = _testbed_analysis(runs, {"s_roll_pct": None, "s_pitch_pct": None}, {"s_roll_pct": None, "s_pitch_pct": None},
                          red=None)
    assert c["s_bd"]["verdict"] == NOT_TESTED and c["s_a_cot_a"]["verdict"] == NOT_TESTED


# --- small findings ----------------------------------------------------------------------------------


def test_claims_table_wraps_at_words_never_cuts(capsys):
    claim = "position control gets stuck on the testbed (from the start, and again after being repositioned into B)"
    echo_claims([{"claim": claim, "verdict": "not tested"}, {"claim": "short", "verdict": YES}], width=50)
    out = capsys.readouterr().out
    assert all(len(line) <= 50 for line in out.splitlines())
    body = " ".join(line[len("not tested  "):] for line in out.splitlines()[1:-1])
    assert " ".join(body.split()) == claim  # every word whole, in order


def test_progress_names_scenario_angle_controller_and_repetition():
    spec = SimpleNamespace(tag="walk:20", run_index=2)
    rec = SimpleNamespace(spec=spec, scenario_name="incline_walk", label="position", seed=7)
    assert run_name(rec) == "incline_walk 20 deg / position run 3 (seed 7)"
    rec.spec = SimpleNamespace(tag="testbed:repositioned", run_index=1)
    rec.scenario_name = "testbed"
    assert run_name(rec) == "testbed repositioned / position run 2 (seed 7)"


def test_incline_points_say_fails_not_completed():
    assert point_label({"success": False, "status": "completed", "progress_m": 0.04}, "walk") == "fails\nclimbed 4 cm"
    assert point_label({"success": True, "status": "goal_reached", "progress_m": 1.0}, "walk") == "walks\ngoal_reached"
    assert point_label({"success": False, "status": "completed", "slip_m": 0.071}, "static") == "fails\nslid 7.1 cm"


def test_leg_plus_posture_syntax_is_shared():
    assert leg_and_posture("impedance+inclination", None) == ("impedance", True)
    assert leg_and_posture("impedance + inclination", True) == ("impedance", True)
    assert leg_and_posture("position", False) == ("position", False)
    assert leg_and_posture(None, None) == (None, None)
    with pytest.raises(UserInputError, match="--no-inclination"):
        leg_and_posture("impedance+inclination", False)


def test_misspelled_scenario_gets_did_you_mean():
    from weaver_sandbox.config.scenario import ScenarioError, load_scenario

    with pytest.raises(ScenarioError, match="did you mean 'testbed'"):
        load_scenario("testbd")


def test_top_level_help_lists_every_command_uncut():
    assert all(len(c.summary) <= 60 and not c.summary.endswith("...") for c in COMMANDS.values())
    out = CliRunner().invoke(main, ["--help"], terminal_width=80).output
    for name, command in COMMANDS.items():
        assert re.search(rf"^  {name} +{re.escape(command.summary)}$", out, re.M), name
    assert "..." not in out.split("Commands:")[1]


def test_the_records_own_outputs_do_not_make_the_commit_dirty(tmp_path):
    import subprocess

    from weaver_sandbox.studies.reproduce.readme import git_commit

    def git(*args):
        subprocess.run(["git", "-C", str(tmp_path), *args], check=True, capture_output=True)

    git("init", "-q")
    (tmp_path / "docs" / "reproduction").mkdir(parents=True)
    for name in ("README.md", "docs/reproduction/r.json", "code.py"):
        (tmp_path / name).write_text("a\n")
    git("add", ".")
    git("-c", "user.email=t@t", "-c", "user.name=t", "commit", "-qm", "x")
    (tmp_path / "README.md").write_text("b\n")
    (tmp_path / "docs/reproduction/r.json").write_text("b\n")
    assert not git_commit(tmp_path).endswith("-dirty")
    (tmp_path / "code.py").write_text("b\n")
    assert git_commit(tmp_path).endswith("-dirty")
