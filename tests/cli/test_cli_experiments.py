"""`weaver compare`, `incline`, `reproduce`, `scenarios`, `controllers` through click's runner: short
runs write complete folders; bad input exits 2 with one line before anything runs or is written."""

import csv
import json

import pytest
from click.testing import CliRunner

from weaver_sandbox.cli import main


def _invoke(args):
    return CliRunner().invoke(main, args)


def _rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_compare_writes_csv_summary_markdown_plots_and_run_folders(tmp_path):
    out = tmp_path / "cmp"
    res = _invoke(["compare", "flat", "--runs", "2", "--duration", "1.5", "--seed", "5", "--out", str(out)])
    assert res.exit_code == 0, res.output
    rows = _rows(out / "comparison.csv")
    assert len(rows) == 4 and {r["controller"] for r in rows} == {"position", "impedance + inclination"}
    assert all(r["status"] == "completed" and float(r["duration_s"]) > 1.0 for r in rows)
    assert {r["seed"] for r in rows[:2]} == {r["seed"] for r in rows[2:]}  # paired seeds
    for r in rows:
        assert (out / r["run_dir"] / "metrics.json").is_file() and (out / r["run_dir"] / "roll_pitch.png").is_file()
    data = json.loads((out / "comparison.json").read_text())
    assert data["reference"] == "position" and data["summary"]["flat"]["position"]["n_runs"] == 2
    assert "s_roll_pct" in data["variance_reduction_pct"]["flat"]["impedance + inclination"]["whole run"]
    assert "| impedance + inclination | 2 |" in (out / "comparison.md").read_text()
    # not a terminal: one line per finished run, progress in simulated seconds and the time left
    lines = [ln for ln in res.stderr.splitlines() if ln.startswith("compare: ")]
    assert len(lines) == 4 and lines[0].startswith("compare: 1/4 runs, 25 % of the simulated time, about ")
    assert lines[-1].startswith("compare: 4/4 runs, 100 % of the simulated time, about 0 s left: flat / ")
    assert {"metrics_flat.png", "roll_pitch_flat.png", "phase_planes_flat.png"} <= {p.name for p in out.glob("*.png")}
    assert "S_roll %" in res.output and "impedance + inclination" in res.output
    assert not list(tmp_path.glob(".cmp.partial-*"))


@pytest.mark.parametrize("args, words", [
    (["no_such_scenario"], "no_such_scenario"),
    (["flat", "--controllers", "position,nonexistent"], "nonexistent"),
    (["flat", "--controllers", "position,position"], "listed twice"),
    (["flat", "--set", "terrain.angle_deg=5"], "terrain.angle_deg"),
    (["flat", "--set", "controller.leg_params.bogus=1", "--controllers", "impedance"], "bogus"),
    (["flat", "--runs", "0"], "--runs"),
    (["flat", "--duration", "-1"], "--duration"),
    (["flat", "--workers", "0"], "--workers"),
    (["flat", "flat"], "listed twice"),
])
def test_compare_bad_input_exits_2_before_running(tmp_path, args, words):
    out = tmp_path / "cmp"
    res = _invoke(["compare", *args, "--out", str(out)])
    assert res.exit_code == 2, res.output
    assert words in res.output and "Traceback" not in res.output
    assert not out.exists() and not list(tmp_path.iterdir())


def test_compare_plugin_file_and_process_pool_give_the_same_numbers(tmp_path):
    plugin = tmp_path / "my_leg.py"
    plugin.write_text("from weaver_sandbox.core.controllers.position import PositionLegController\n\n\n"
                      "class MyLeg(PositionLegController):\n    \"\"\"Position control under another name.\"\"\"\n")
    sets = f"position,{plugin}:MyLeg"
    common = ["compare", "flat", "--runs", "1", "--duration", "1", "--controllers", sets, "--no-plots"]
    one = _invoke([*common, "--out", str(tmp_path / "one")])
    two = _invoke([*common, "--workers", "2", "--out", str(tmp_path / "two")])
    assert one.exit_code == 0 and two.exit_code == 0, one.output + two.output
    a, b = _rows(tmp_path / "one" / "comparison.csv"), _rows(tmp_path / "two" / "comparison.csv")
    keep = ("controller", "seed", "status", "distance_m", "mean_power_w", "cot", "roll_var_rad2")
    assert [{k: r[k] for k in keep} for r in a] == [{k: r[k] for k in keep} for r in b]
    assert a[0]["distance_m"] == a[1]["distance_m"]  # the plug-in is position control: same run


def _runtime_registered_leg(tmp_path):
    """A leg plug-in in a file, registered under a short name in this process only (as tutorial 07 does)."""
    from weaver_sandbox.core.controllers import registry

    plugin = tmp_path / "my_leg.py"
    plugin.write_text("from weaver_sandbox.core.controllers.position import PositionLegController\n\n\n"
                      "class MyLeg(PositionLegController):\n    \"\"\"Position control under another name.\"\"\"\n")
    name = f"runtime_{tmp_path.name}"
    registry.register(name, f"{plugin}:MyLeg")
    return name


def test_plugin_registered_at_run_time_runs_in_worker_processes(tmp_path):
    name = _runtime_registered_leg(tmp_path)
    out = tmp_path / "cmp"
    res = _invoke(["compare", "flat", "--runs", "2", "--duration", "0.5", "--controllers", name, "--workers", "2",
                   "--no-plots", "--out", str(out)])
    assert res.exit_code == 0, res.output
    rows = _rows(out / "comparison.csv")
    assert [r["controller"] for r in rows] == [name, name] and all(r["status"] == "completed" for r in rows)


@pytest.mark.slow
def test_compare_on_a_dask_cluster_matches_local_processes(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    name = _runtime_registered_leg(tmp_path)
    common = ["compare", "flat", "--runs", "2", "--duration", "0.5", "--controllers", f"position,{name}", "--no-plots"]
    local = _invoke([*common, "--workers", "2", "--out", str(tmp_path / "local")])
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None) as cl:
        dask = _invoke([*common, "--scheduler", cl.scheduler_address, "--out", str(tmp_path / "dask")])
    assert local.exit_code == 0 and dask.exit_code == 0, local.output + dask.output
    keep = ("controller", "seed", "status", "distance_m", "mean_power_w", "cot", "roll_var_rad2")
    a, b = _rows(tmp_path / "local" / "comparison.csv"), _rows(tmp_path / "dask" / "comparison.csv")
    assert [{k: r[k] for k in keep} for r in a] == [{k: r[k] for k in keep} for r in b]


def test_incline_writes_json_markdown_and_plot(tmp_path):
    out = tmp_path / "inc"
    res = _invoke(["incline", "--controllers", "position", "--angles", "20", "--static-angles", "30",
                   "--walk-duration", "2", "--static-duration", "1.5", "--out", str(out)])
    assert res.exit_code == 0, res.output
    data = json.loads((out / "incline.json").read_text())
    pos = data["controllers"]["position"]
    walk, static = pos["walk"]["angles"][0], pos["static"]["angles"][0]
    assert walk["angle_deg"] == 20.0 and not walk["success"]  # 2 s cannot climb 0.5 m: documented criterion
    assert "climbed only" in walk["reason"]
    assert static["angle_deg"] == 30.0 and static["success"] and static["slip_m"] < 0.02
    assert data["criteria"]["walk"]["min_progress_m"] == 0.5
    assert (out / "incline.png").stat().st_size > 0 and (out / "runs" / "static" / "position" / "30deg").is_dir()
    assert "stands up to" in res.output


@pytest.mark.parametrize("args, words", [
    (["--angles", "10,x"], "not a number"), (["--angles", "75"], "[0, 60]"),
    (["--static-angles", "30,30"], "listed twice"), (["--controllers", "bogus"], "bogus"),
    (["--walk-duration", "0"], "--walk-duration"), (["--set", "terrain.nope=1"], "nope"),
])
def test_incline_bad_input_exits_2(tmp_path, args, words):
    res = _invoke(["incline", *args, "--out", str(tmp_path / "inc")])
    assert res.exit_code == 2, res.output
    assert words in res.output and "Traceback" not in res.output
    assert not (tmp_path / "inc").exists()


@pytest.mark.parametrize("args, words", [(["--runs", "0"], "--runs"), (["--workers", "0"], "--workers"),
                                         (["--max-duration", "-2"], "--max-duration"), (["--seed", "-1"], "--seed")])
def test_reproduce_bad_input_exits_2(tmp_path, args, words):
    res = _invoke(["reproduce", *args, "--out", str(tmp_path / "rep")])
    assert res.exit_code == 2, res.output
    assert words in res.output and not (tmp_path / "rep").exists()


@pytest.mark.slow
def test_reproduce_end_to_end_with_capped_runs(tmp_path):
    """Every experiment of the quick reproduction, each run capped at 3 s (the full quick default takes
    ~5 min here; the numbers of a capped run are not the paper's experiments and the report says so)."""
    out = tmp_path / "rep"
    res = _invoke(["reproduce", "--max-duration", "3", "--workers", "2", "--no-run-plots", "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert "smoke test: every run capped at 3 s of simulated time" in res.stderr  # before the verdicts
    md = (out / "report.md").read_text()
    for text in ("Table IV", "Table V", "Incline limits", "Multi-terrain testbed", "capped at 3 s", "124.2 +- 8.5",
                 "58.51", "fig12_testbed_cot.png"):
        assert text in md, text
    a = json.loads((out / "reproduce.json").read_text())
    assert a["n_runs"] == len(_rows(out / "runs.csv")) == 21
    assert {c["id"] for c in a["checks"]} == {"flat_table_iv", "flat_cot_ratio", "imp_walks_30",
                                              "pos_fails_above_20", "imp_lower_cot_incline", "imp_stands_45",
                                              "imp_testbed_end", "pos_testbed_stuck", "s_bd", "s_a_cot_a"}
    assert "\n" + "report:" in "\n" + res.output and "verdict" in res.output
    for name in ("table_iv.png", "table_v.png", "incline.png", "fig12_testbed_cot.png", "fig13_phase_planes.png"):
        assert (out / name).stat().st_size > 1000


def test_scenarios_lists_names_and_descriptions():
    res = _invoke(["scenarios"])
    assert res.exit_code == 0, res.output
    for name in ("flat", "testbed", "incline_walk", "incline_static", "slope_30"):
        assert f"\n{name} " in "\n" + res.output
    assert "multi-terrain testbed" in res.output


def test_controllers_lists_kinds_and_parameter_defaults():
    res = _invoke(["controllers"])
    assert res.exit_code == 0, res.output
    assert "impedance  [leg]" in res.output and "inclination  [posture]" in res.output
    assert "c_virt_n_per_m" in res.output and "= 1044.0" in res.output and "k_p1" in res.output
    res = _invoke(["controllers", "--kind", "posture"])
    assert res.exit_code == 0 and "impedance" not in res.output and "inclination" in res.output
    assert _invoke(["controllers", "--kind", "arm"]).exit_code == 2
