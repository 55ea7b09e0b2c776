"""`weaver run` through click's runner: a short headless run writes a complete results folder."""

import json

import yaml
from click.testing import CliRunner

from weaver_sandbox.cli import main


def test_run_writes_resolved_scenario_series_metrics_and_plots(tmp_path):
    out = tmp_path / "flat"
    res = CliRunner().invoke(main, ["run", "flat", "--duration", "2", "--seed", "3", "--controller", "impedance",
                                    "--set", "command.forward_mps=0.05", "--out", str(out)])
    assert res.exit_code == 0, res.output
    metrics = json.loads((out / "metrics.json").read_text())
    for key in ("status", "distance_m", "duration_s", "mean_velocity_mps", "mean_power_w", "cot",
                "roll_var_rad2", "pitch_var_rad2", "roughness_ra_m"):
        assert key in metrics
    assert metrics["status"] == "completed"
    resolved = yaml.safe_load((out / "scenario.yaml").read_text())
    assert resolved["seed"] == 3 and resolved["duration_s"] == 2.0
    assert resolved["controller"]["leg"] == "impedance" and resolved["command"]["forward_mps"] == 0.05
    header = (out / "series.csv").read_text().splitlines()[0].split(",")
    assert "q_rad_l2_femur" in header and "servo_power_w" in header
    assert {p.name for p in out.glob("*.png")} >= {"roll_pitch.png", "feet.png", "torques.png"}


def test_run_rejects_bad_override_with_one_line_and_exit_2(tmp_path):
    res = CliRunner().invoke(main, ["run", "flat", "--set", "terrain.angle_deg=25", "--out", str(tmp_path / "x")])
    assert res.exit_code == 2
    assert "terrain.angle_deg" in res.output and "Traceback" not in res.output
    assert not (tmp_path / "x").exists()


def test_run_rejects_unknown_controller(tmp_path):
    res = CliRunner().invoke(main, ["run", "flat", "--controller", "nonexistent", "--out", str(tmp_path / "x")])
    assert res.exit_code == 2
    assert "nonexistent" in res.output


def test_two_runs_of_one_seed_write_identical_metrics(tmp_path):
    """metrics.json holds what the run measured; wall time, memory and host go to run.json beside it."""
    outs = [tmp_path / "a", tmp_path / "b"]
    for out in outs:
        res = CliRunner().invoke(main, ["run", "flat", "--duration", "0.3", "--no-plots", "--out", str(out)])
        assert res.exit_code == 0, res.output
    assert (outs[0] / "metrics.json").read_bytes() == (outs[1] / "metrics.json").read_bytes()
    env = json.loads((outs[0] / "run.json").read_text())
    assert {"wall_time_s", "peak_rss_mib", "host", "python", "versions"} <= set(env)
    assert "wall_time_s" not in json.loads((outs[0] / "metrics.json").read_text())
