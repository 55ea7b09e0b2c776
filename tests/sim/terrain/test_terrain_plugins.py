"""A terrain type of one's own (tutorials/my_stairs.py): one file, selected from a scenario file by
target, validated by its own config class, matching its built geometry, and usable in worker
processes (compare --workers 2, and a pickled scenario in a fresh interpreter)."""

import pickle
import subprocess
import sys

import numpy as np
import pybullet
import pytest
from pybullet_utils.bullet_client import BulletClient

from weaver_sandbox.config.scenario import ScenarioError, load_scenario
from weaver_sandbox.sim.terrain import make_terrain

from support.paths import REPO_ROOT
from support.terrain import ray_heights

pytestmark = pytest.mark.sim

STAIRS = REPO_ROOT / "tutorials" / "my_stairs.yaml"


def test_the_file_target_is_stored_absolute_and_validated_by_its_config(tmp_path):
    sc = load_scenario(STAIRS)
    assert sc.terrain.type == f"{(REPO_ROOT / 'tutorials' / 'my_stairs.py').resolve()}:Stairs"
    assert type(sc.terrain).__name__ == "StairsConfig" and sc.terrain.steps == 4
    dumped = sc.dump_resolved(tmp_path / "run" / "scenario.yaml")  # names the file outside its folder (issue 15)
    assert load_scenario(dumped, plugin_roots=[REPO_ROOT / "tutorials"]) == sc


@pytest.mark.parametrize(("override", "key", "problem"), [
    ("terrain.rise=0.03", "terrain.rise", "did you mean 'rise_m'?"),
    ("terrain.rise_m=0.5", "terrain.rise_m", "must be <= 0.1 (got 0.5)"),
    ("terrain.steps=2.5", "terrain.steps", "must be an integer"),
    ("terrain.type=nowhere.py:Stairs", "terrain.type", "terrain type file not found"),
])
def test_bad_keys_of_the_plugin_type_fail_at_load(override, key, problem):
    with pytest.raises(ScenarioError) as info:
        load_scenario(STAIRS, [override])
    assert info.value.key == key and problem in info.value.problem, str(info.value)


def test_stairs_heights_match_rays():
    sc = load_scenario(STAIRS)
    terrain = make_terrain(sc.terrain, np.random.default_rng(0), sc.start)
    client = BulletClient(connection_mode=pybullet.DIRECT)
    try:
        assert len(terrain.build(client)) == 1 + sc.terrain.steps
        rng = np.random.default_rng(1)
        x, y = rng.uniform(-0.2, 2.5, 3000), rng.uniform(-0.7, 0.7, 3000)
        assert np.max(np.abs(ray_heights(client, x, y) - terrain.height_at(x, y))) < 1e-6
    finally:
        client.disconnect()
    assert terrain.height_at(2.0, 0.0) == pytest.approx(sc.terrain.steps * sc.terrain.rise_m)


def test_a_pickled_scenario_with_the_plugin_terrain_loads_in_a_fresh_interpreter():
    sc = load_scenario(STAIRS)
    code = ("import pickle, sys; sc = pickle.loads(sys.stdin.buffer.read()); "
            "print(type(sc.terrain).__name__, sc.terrain.rise_m)")
    out = subprocess.run([sys.executable, "-c", code], input=pickle.dumps(sc), capture_output=True, check=True)
    assert out.stdout.decode().split() == ["StairsConfig", "0.02"]


def test_compare_runs_the_plugin_terrain_in_two_worker_processes(tmp_path):
    out = tmp_path / "cmp"
    cmd = [sys.executable, "-m", "weaver_sandbox", "compare", str(STAIRS), "--runs", "2", "--workers", "2",
           "--duration", "1.0", "--controllers", "impedance+inclination", "--no-plots", "--out", str(out)]
    done = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stderr.count(": completed") == 2 and "2 completed" in done.stdout
    assert len(list((out / "runs").rglob("scenario.yaml"))) == 2
