"""Parameter sweeps: identical per-run results on every executor, resumption without repeating or
losing runs, seeds keyed by the design, one clear line and exit code 2 for a bad sweep file."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest
import yaml
from click.testing import CliRunner

from weaver_sandbox.cli import main
from weaver_sandbox.studies import batch
from weaver_sandbox.studies import sweep as sw

from support.paths import REPO_ROOT

SMALL = {"base": "flat", "set": ["duration_s=1.0", "controller.leg=impedance"],
         "grid": {"controller.leg_params.omega0_rad_s": [0.89, 1.5]}, "seeds": 2, "root_seed": 11,
         "metrics": ["cot", "distance_m", "roll_var_rad2"]}


def write(tmp_path, data, name="s.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data) if not isinstance(data, str) else data)
    return path


def records(out):
    return {p.stem: json.loads(p.read_text()) for p in sorted((out / "runs").glob("*.json"))}


def comparable(recs):
    return {k: sw.comparable(v) for k, v in recs.items()}


def test_design_order_and_seeds_keyed_by_run_index(tmp_path):
    s = sw.load_sweep(write(tmp_path, SMALL | {"base": ["flat", "slope_10"]}))
    assert [r.index for r in s.runs] == list(range(8))
    assert [(r.base, r.params["controller.leg_params.omega0_rad_s"], r.replicate) for r in s.runs[:4]] == [
        ("flat", 0.89, 0), ("flat", 0.89, 1), ("flat", 1.5, 0), ("flat", 1.5, 1)]
    assert [r.seed for r in s.runs] == [batch.run_seed(11, i) for i in range(8)]
    assert len({r.seed for r in s.runs}) == 8 and len({r.run_id for r in s.runs}) == 8
    assert s.runs[0].scenario.seed == s.runs[0].seed and s.runs[0].scenario.controller.leg == "impedance"
    paired = sw.load_sweep(write(tmp_path, SMALL | {"common_seeds": True}))
    assert [r.seed for r in paired.runs] == [batch.run_seed(11, r) for r in (0, 1, 0, 1)]
    explicit = sw.load_sweep(write(tmp_path, SMALL | {"seeds": 1, "grid": {"seed": [3, 5]}}))
    assert [r.seed for r in explicit.runs] == [3, 5]


def test_random_design_is_reproducible_and_in_range(tmp_path):
    data = SMALL | {"grid": {"controller.leg": ["position", "impedance"]}, "seeds": 1,
                    "set": ["duration_s=1.0"],
                    "random": {"count": 5, "params": {"gait.step_height_m": {"uniform": [0.03, 0.06]},
                                                      "gait.pattern": {"choice": ["tripod", "ripple"]}}}}
    a, b = sw.load_sweep(write(tmp_path, data)), sw.load_sweep(write(tmp_path, data, "t.yaml"))
    assert len(a.runs) == 10 and [r.params for r in a.runs] == [r.params for r in b.runs]
    heights = [r.params["gait.step_height_m"] for r in a.runs]
    assert all(0.03 <= h <= 0.06 for h in heights) and len(set(heights)) == 5
    # the same 5 samples are crossed with both controllers
    assert heights[:5] == heights[5:]


@pytest.mark.slow
def test_serial_processes_and_dask_cluster_give_identical_runs(tmp_path):
    path = write(tmp_path, SMALL)
    s = sw.load_sweep(path)
    serial = sw.run_sweep(s, tmp_path / "serial", workers=1)
    pool = sw.run_sweep(s, tmp_path / "pool", workers=2)
    assert serial.complete and pool.complete and serial.ran == pool.ran == 4
    ref = comparable(records(tmp_path / "serial"))
    assert len(ref) == 4 and all(r["status"] == "completed" for r in ref.values())
    assert comparable(records(tmp_path / "pool")) == ref
    assert len({r["pid"] for r in records(tmp_path / "pool").values()}) == 2  # really two processes
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None) as cl:
        dask = sw.run_sweep(s, tmp_path / "dask", scheduler=cl.scheduler_address)
    assert dask.complete and comparable(records(tmp_path / "dask")) == ref
    csv = (tmp_path / "dask" / "sweep.csv").read_text().splitlines()
    assert csv[0].startswith("index,run_id,point,replicate,base,seed,controller.leg_params.omega0_rad_s,status,cot")
    assert len(csv) == 5 and (tmp_path / "dask" / "summary.csv").is_file()
    assert list((tmp_path / "dask").glob("cot_*.png"))


def test_stopped_sweep_resumes_without_repeating_or_losing_runs(tmp_path):
    s = sw.load_sweep(write(tmp_path, SMALL))
    out = tmp_path / "out"
    first = sw.run_sweep(s, out, workers=1, stop_after=3, plots=False)
    assert (first.ran, first.skipped, first.complete) == (3, 0, False)
    before = {p.name: (p.stat().st_mtime_ns, p.read_text()) for p in (out / "runs").glob("*.json")}
    assert len(before) == 3
    rows = (out / "sweep.csv").read_text().splitlines()[1:]
    assert sum(",completed," in r for r in rows) == 3 and len(rows) == 4  # the missing run has an empty status
    second = sw.run_sweep(s, out, workers=1, plots=False)
    assert (second.ran, second.skipped, second.complete) == (1, 3, True)
    after = {p.name: (p.stat().st_mtime_ns, p.read_text()) for p in (out / "runs").glob("*.json")}
    assert len(after) == 4 and all(after[k] == v for k, v in before.items())  # finished runs untouched
    third = sw.run_sweep(s, out, workers=1, plots=False)
    assert (third.ran, third.skipped) == (0, 4)


@pytest.mark.parametrize("workers", ["1", pytest.param("2", marks=pytest.mark.slow)])
def test_sweep_killed_with_sigint_continues_on_rerun(tmp_path, workers):
    path = write(tmp_path, SMALL | {"set": ["duration_s=2.0", "controller.leg=impedance"]})
    out = tmp_path / "out"
    cmd = [sys.executable, "-c", "from weaver_sandbox.cli import main; main()", "sweep", str(path), "--workers",
           workers, "--no-plots", "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and len(list((out / "runs").glob("*.json"))) < 1:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)  # like Ctrl-C: the sweep and its worker processes
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err
    before = {p.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*.json")}
    assert 1 <= len(before) < 4
    assert not [p for p in (out / "runs").iterdir() if p.name.endswith(".tmp")]  # no half-written file
    res = CliRunner().invoke(main, ["sweep", str(path), "--workers", workers, "--no-plots", "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert f"{len(before)} done before, {4 - len(before)} run now" in res.output
    after = {p.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*.json")}
    assert len(after) == 4 and all(after[k] == v for k, v in before.items())


BAD = [
    ({"base": "flat", "grid": {"controller.leg_params.omega0_rad_s": [1.0]}, "sedes": 2}, "sedes", "unknown key"),
    ({"base": "flat", "grid": {"terrain.angle_deg": [10]}}, "terrain.angle_deg", "unknown key"),
    ({"base": "flat", "set": ["controller.leg=impedance"], "grid": {"controller.leg_params.omega0": [1.0]}},
     "run 0", "unknown parameter 'omega0'"),
    ({"base": "flat", "grid": {"command.forward_mps": [0.1, 2.0]}}, "command.forward_mps", "must be <= 0.5"),
    ({"base": "flat", "metrics": ["cot", "speed"]}, "metrics", "unknown metric 'speed'"),
    ({"base": "flat", "grid": {"seed": [1, 2]}, "seeds": 3}, "", "seeds must be 1"),
    ({"base": "nosuchscenario"}, "run 0", "no such built-in scenario"),
    ({"base": "flat", "random": {"count": 3, "params": {"gait.step_height_m": {"uniform": [0.06, 0.03]}}}},
     "random.params", "need lo < hi"),
    ("base: flat\ngrid: [1, 2\n", "line", "YAML syntax error"),
    # counted before expanding: 30**8 points used to be built first (MemoryError traceback)
    ({"base": "flat", "grid": {k: [0.5 + i / 100 for i in range(30)] for k in (
        "terrain.friction", "command.forward_mps", "duration_s", "gait.step_height_m", "goal.distance_m",
        "command.yaw_rate_rps", "sim.physics_rate_hz", "seed")}}, "", "expands to 656100000000 runs (limit 200000)"),
    ("base: flat\ngrid: {terrain.friction: [.nan, 0.5]}\n", "terrain.friction", "value 0 must be a finite number"),
    ({"base": "flat", "random": {"count": 2, "params": {"seed": {"integers": [0, 10**23]}}}},
     "random.params.seed", "bounds must lie in"),
    ({"base": "flat", "random": {"count": 2, "params": {"terrain.friction": {"uniform": [-1.7e308, 1.7e308]}}}},
     "random.params.terrain.friction", "less than 1.7e308 apart"),
]


@pytest.mark.parametrize("data,key,problem", BAD)
def test_bad_sweep_file_is_one_line_and_exit_2(tmp_path, data, key, problem):
    path = write(tmp_path, data)
    res = CliRunner().invoke(main, ["sweep", str(path), "--out", str(tmp_path / "out")])
    assert res.exit_code == 2, res.output
    lines = [line for line in res.output.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in res.output, res.output
    assert str(path) in lines[0] and key in lines[0] and problem in lines[0], lines[0]
    assert not (tmp_path / "out").exists()


def test_scheduler_without_dask_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "dask.distributed", None)  # import fails as if the extra were missing
    res = CliRunner().invoke(main, ["sweep", str(write(tmp_path, SMALL)), "--scheduler", "tcp://127.0.0.1:1",
                                    "--out", str(tmp_path / "out")])
    assert res.exit_code == 2 and "pip install 'weaver-sandbox[dask]'" in res.output


def test_example_sweep_files_validate():
    root = str(REPO_ROOT / "sweeps")
    names = sorted(f for f in os.listdir(root) if f.endswith(".yaml"))
    assert names
    for name in names:
        s = sw.load_sweep(os.path.join(root, name))
        assert len(s.runs) >= 4 and s.spec.swept_keys


def test_known_metric_names_are_exactly_the_keys_summarize_returns():
    import numpy as np

    from weaver_sandbox.core.metrics import SUMMARY_KEYS, summarize
    from weaver_sandbox.studies.runner import SeriesRecorder

    rng = np.random.default_rng(0)
    series = {k: rng.random((5, *s)) > 0.5 if k == "contact" else rng.random((5, *s))
              for k, s in SeriesRecorder.SHAPES.items()}
    series["t_s"] = np.arange(5) * 0.02
    assert tuple(summarize(series)) == SUMMARY_KEYS
    assert "cot" in SUMMARY_KEYS and "status" not in SUMMARY_KEYS


def test_truncated_run_file_is_run_again_not_counted_as_done(tmp_path):
    """Issue 15: a runs/*.json cut short by a kill counted as done and broke every rerun's aggregation."""
    s = sw.load_sweep(write(tmp_path, SMALL))
    out = tmp_path / "out"
    first = sw.run_sweep(s, out, workers=1, stop_after=2, plots=False)
    assert first.ran == 2
    victim = sorted((out / "runs").glob("*.json"))[0]
    victim.write_text(victim.read_text()[:40])  # truncated mid-record
    second = sw.run_sweep(s, out, workers=1, plots=False)
    assert second.complete and (second.ran, second.skipped) == (3, 1)
    assert json.loads(victim.read_text())["status"] == "completed"


TINY = {"base": "flat", "set": ["duration_s=0.5"], "seeds": 2, "metrics": ["cot", "distance_m"]}


def test_a_run_file_with_a_metric_that_is_not_a_number_is_run_again(tmp_path):
    """Before: `metrics.cot: "x"` in a run file crashed the aggregation (ValueError traceback)."""
    s = sw.load_sweep(write(tmp_path, TINY))
    out = tmp_path / "out"
    sw.run_sweep(s, out, workers=1, plots=False)
    victim = sorted((out / "runs").glob("*.json"))[0]
    record = json.loads(victim.read_text())
    record["metrics"]["cot"] = "x"
    victim.write_text(json.dumps(record))
    again = sw.run_sweep(s, out, workers=1, plots=False)
    assert (again.ran, again.skipped, [p.name for p in again.broken]) == (1, 1, [victim.name])
    assert isinstance(json.loads(victim.read_text())["metrics"]["cot"], float)


@pytest.mark.parametrize("edit", ["summary.csv", "sweep.csv", "design.json", "run file is a folder"])
def test_a_rerun_refuses_to_overwrite_what_the_user_changed(tmp_path, edit):
    """Before: a rerun replaced a user's edits of summary.csv / sweep.csv without a word, and a folder in
    place of a run file ended in IsADirectoryError after the run."""
    path = write(tmp_path, TINY)
    out = tmp_path / "out"
    args = ["sweep", str(path), "--workers", "1", "--no-plots", "--out", str(out)]
    assert CliRunner().invoke(main, args).exit_code == 0
    assert CliRunner().invoke(main, args).exit_code == 0  # an untouched folder reruns
    if edit == "run file is a folder":
        victim = sorted((out / "runs").glob("*.json"))[0]
        victim.unlink()
        victim.mkdir()
        expected = f"runs/{victim.name} is not a file"
    else:
        victim = out / edit
        victim.write_text(victim.read_text() + "MY EDIT\n")
        expected = (f"{edit} was changed after weaver wrote it" if edit != "design.json"
                    else "a design.json that is not a weaver sweep design")  # no longer JSON
    before = sorted(p.name for p in out.rglob("*"))
    res = CliRunner().invoke(main, args)
    lines = [line for line in res.output.splitlines() if line.startswith("Error")]
    assert res.exit_code == 2 and len(lines) == 1 and expected in lines[0], res.output
    assert sorted(p.name for p in out.rglob("*")) == before
    if edit != "run file is a folder":
        assert victim.read_text().endswith("MY EDIT\n")


def test_a_null_grid_value_reaches_a_scenario_key_that_may_be_null(tmp_path):
    """Before: refused as 'grid.goal.distance_m.0.bool: must be true or false (got null)'."""
    s = sw.load_sweep(write(tmp_path, {"base": "flat", "grid": {"goal.distance_m": [None, 1.0]}}))
    assert [r.scenario.goal.distance_m for r in s.runs] == [None, 1.0]
