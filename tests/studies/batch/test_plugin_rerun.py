"""A results folder reruns on its own: the plug-in files its scenario names are copied into it.

A scenario file may name plug-in files only inside its own folder tree, so a results folder's
scenario.yaml that named the original file (elsewhere) by absolute path was refused on rerun.
"""


import pytest
import yaml
from click.testing import CliRunner

from weaver_sandbox.cli import main

from support.paths import REPO_ROOT

TUTORIALS = REPO_ROOT / "tutorials"


def _run(args):
    return CliRunner().invoke(main, ["run", *args, "--no-plots"])


@pytest.mark.sim
def test_controller_file_is_copied_and_the_folder_reruns_to_the_same_series(tmp_path):
    first = tmp_path / "first"
    res = _run(["flat", "--controller", f"{TUTORIALS / 'my_controller.py'}:CompliantPositionController",
                "--duration", "0.5", "--out", str(first)])
    assert res.exit_code == 0, res.output
    saved = yaml.safe_load((first / "scenario.yaml").read_text(encoding="utf-8"))
    assert saved["controller"]["leg"] == "plugins/controller_leg/my_controller.py:CompliantPositionController"
    copy = first / "plugins" / "controller_leg" / "my_controller.py"
    assert copy.read_bytes() == (TUTORIALS / "my_controller.py").read_bytes()
    again = tmp_path / "again"
    res = _run([str(first / "scenario.yaml"), "--out", str(again)])
    assert res.exit_code == 0, res.output
    assert (again / "series.csv").read_bytes() == (first / "series.csv").read_bytes()


@pytest.mark.sim
def test_terrain_file_from_a_scenario_file_is_copied_and_reruns(tmp_path):
    first = tmp_path / "stairs"
    res = _run([str(TUTORIALS / "my_stairs.yaml"), "--duration", "0.3", "--out", str(first)])
    assert res.exit_code == 0, res.output
    saved = yaml.safe_load((first / "scenario.yaml").read_text(encoding="utf-8"))
    assert saved["terrain"]["type"] == "plugins/terrain_type/my_stairs.py:Stairs"
    res = _run([str(first / "scenario.yaml"), "--out", str(tmp_path / "again")])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "again" / "series.csv").read_bytes() == (first / "series.csv").read_bytes()


@pytest.mark.sim
def test_a_built_in_controller_writes_no_plugin_folder(tmp_path):
    res = _run(["flat", "--duration", "0.2", "--out", str(tmp_path / "r")])
    assert res.exit_code == 0, res.output
    assert not (tmp_path / "r" / "plugins").exists()
    assert yaml.safe_load((tmp_path / "r" / "scenario.yaml").read_text(encoding="utf-8"))["controller"]["leg"] == \
        "position"
