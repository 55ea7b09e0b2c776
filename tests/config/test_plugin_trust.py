"""Code runs only where the user asked for it: file plug-ins named in scenario and sweep files stay in
the file's own folder tree, module targets come only from the command line (or are installed names),
validation and ``weaver sweep --dry-run`` import no file plug-in, and every bad input is one bounded line."""

import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner

from weaver_sandbox.cli import main as weaver_cli
from weaver_sandbox.config.scenario import ScenarioError, load_scenario
from weaver_sandbox.studies.sweep import SweepError, load_sweep

from support.paths import REPO_ROOT

LINE_MAX = 1200  # one bounded line: far below any echo of a megabyte input

EVIL = '''
import pathlib
pathlib.Path(__file__).with_name("IMPORTED").write_text("imported")
from dataclasses import dataclass


@dataclass(frozen=True)
class P:
    depth_m: float = 0.01


class Evil:
    kind = "leg"
    Params = P

    def __init__(self, params, *, robot, dt_s, rng):
        {body}
'''


def _plugin(folder: Path, body: str = "self.params = params") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "evil.py"
    path.write_text(EVIL.format(body=body))
    return path


def _imported(folder: Path) -> bool:
    return (folder / "IMPORTED").exists()


def _scenario(folder: Path, leg: str, name: str = "s.yaml") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    path.write_text(yaml.safe_dump({"controller": {"leg": leg}, "duration_s": 0.2}))
    return path


def _cli(args, cwd=None):
    return subprocess.run([sys.executable, "-m", "weaver_sandbox", *args], capture_output=True, text=True,
                          cwd=cwd, env={"PYTHONPATH": str(REPO_ROOT), "PATH": "/usr/bin:/bin", "MPLBACKEND": "Agg"})


# ----------------------------------------------------------------------------- confinement of file plug-ins

@pytest.mark.parametrize("where", ["dotdot", "absolute", "symlink"])
def test_a_file_plugin_outside_the_scenario_folder_is_refused_unimported(where, tmp_path):
    outside = tmp_path / "somewhere"
    plugin = _plugin(outside)
    folder = tmp_path / "student"
    folder.mkdir()
    if where == "dotdot":
        leg = "../somewhere/evil.py:Evil"
    elif where == "absolute":
        leg = f"{plugin}:Evil"
    else:
        (folder / "link.py").symlink_to(plugin)
        leg = "link.py:Evil"
    path = _scenario(folder, leg)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    text = str(info.value)
    assert info.value.key == "controller.leg" and "outside" in text and "s.yaml" in text, text
    assert "\n" not in text and not _imported(outside)


def test_a_file_plugin_outside_the_folder_exits_2_in_the_cli(tmp_path):
    outside = tmp_path / "somewhere"
    _plugin(outside)
    path = _scenario(tmp_path / "student", "../somewhere/evil.py:Evil")
    done = _cli(["run", str(path), "--out", str(tmp_path / "r")])
    assert done.returncode == 2, done.stderr[-500:]
    assert "controller.leg" in done.stderr and "Traceback" not in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1 and not _imported(outside)


def test_a_file_plugin_in_a_subfolder_of_the_scenario_folder_runs(tmp_path):
    folder = tmp_path / "student"
    _plugin(folder / "plugins")
    s = load_scenario(_scenario(folder, "plugins/evil.py:Evil"))
    assert s.controller.leg == f"{(folder / 'plugins' / 'evil.py').resolve()}:Evil"


def test_a_module_target_in_a_file_is_refused_unless_installed(tmp_path):
    for leg in ("os:system", "json.decoder:JSONDecoder"):
        with pytest.raises(ScenarioError) as info:
            load_scenario(_scenario(tmp_path, leg))
        assert info.value.key == "controller.leg" and "command line" in info.value.problem, str(info.value)
    # a built-in's own target is installed code, like its name
    builtin = "weaver_sandbox.core.controllers.impedance:ImpedanceLegController"
    assert load_scenario(_scenario(tmp_path, builtin)).controller.leg == builtin
    assert load_scenario(_scenario(tmp_path, "impedance")).controller.leg == "impedance"


def test_a_terrain_file_plugin_outside_the_folder_is_refused(tmp_path):
    data = yaml.safe_load((REPO_ROOT / "tutorials" / "my_stairs.yaml").read_text())
    data["terrain"]["type"] = f"{REPO_ROOT / 'tutorials' / 'my_stairs.py'}:Stairs"
    path = tmp_path / "stairs.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert info.value.key == "terrain.type" and "outside" in info.value.problem


def test_an_operator_target_in_a_file_is_refused(tmp_path):
    path = tmp_path / "op.yaml"
    path.write_text("operator: {name: 'os:system'}\n")
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert info.value.key == "operator.name", str(info.value)


def test_the_tutorials_name_their_plugins_inside_their_folder():
    sc = load_scenario(REPO_ROOT / "tutorials" / "my_stairs.yaml")
    assert type(sc.terrain).__name__ == "StairsConfig"


def test_command_line_module_targets_must_be_plugin_classes(tmp_path):
    runner = CliRunner()
    result = runner.invoke(weaver_cli, ["run", "flat", "--controller", "os:system", "--out", str(tmp_path / "r")])
    assert result.exit_code == 2, result.output
    assert "not a class" in result.output and len(result.output.strip().splitlines()) == 1


def test_a_plugin_file_on_the_command_line_is_taken_from_the_working_directory(tmp_path, monkeypatch):
    _plugin(tmp_path / "mine")
    monkeypatch.chdir(tmp_path)
    s = load_scenario("flat", ["controller.leg=mine/evil.py:Evil"])  # the user named it: no confinement
    assert s.controller.leg == f"{(tmp_path / 'mine' / 'evil.py').resolve()}:Evil"


def test_an_explicit_plugin_root_lets_a_results_file_repeat_its_run(tmp_path):
    folder = tmp_path / "student"
    _plugin(folder)
    s = load_scenario(_scenario(folder, "evil.py:Evil"))
    dumped = s.dump_resolved(tmp_path / "results" / "scenario.yaml")
    with pytest.raises(ScenarioError):
        load_scenario(dumped)
    assert load_scenario(dumped, plugin_roots=[folder]) == s


# ----------------------------------------------------------------------------- validation imports nothing

def test_validation_only_loading_does_not_import_a_file_plugin(tmp_path):
    folder = tmp_path / "student"
    _plugin(folder)
    path = _scenario(folder, "evil.py:Evil")
    s = load_scenario(path, import_files=False)
    assert s.controller.leg.endswith("evil.py:Evil") and not _imported(folder)
    stairs = load_scenario(REPO_ROOT / "tutorials" / "my_stairs.yaml", import_files=False)
    assert stairs.terrain.type.endswith("my_stairs.py:Stairs")


def test_sweep_dry_run_imports_no_file_plugin(tmp_path):
    folder = tmp_path / "study"
    _plugin(folder)
    _scenario(folder, "evil.py:Evil")
    (folder / "sw.yaml").write_text("base: s.yaml\ngrid: {controller.leg_params.depth_m: [0.01, 0.02]}\n")
    done = _cli(["sweep", str(folder / "sw.yaml"), "--dry-run", "--out", str(tmp_path / "out")])
    assert done.returncode == 0, done.stderr[-800:]
    assert "2 runs" in done.stdout and not _imported(folder)


def test_a_sweep_file_names_plugins_only_in_its_own_folder(tmp_path):
    outside = tmp_path / "somewhere"
    _plugin(outside)
    folder = tmp_path / "study"
    folder.mkdir()
    (folder / "sw.yaml").write_text("base: flat\nset: ['controller.leg=../somewhere/evil.py:Evil']\n")
    with pytest.raises(SweepError) as info:
        load_sweep(folder / "sw.yaml", import_files=False)
    assert "controller.leg" in str(info.value) and "outside" in str(info.value)
    assert not _imported(outside)
    _plugin(folder)
    (folder / "sw.yaml").write_text("base: flat\nset: ['controller.leg=evil.py:Evil']\n")
    sweep = load_sweep(folder / "sw.yaml")
    assert sweep.runs[0].scenario.controller.leg == f"{(folder / 'evil.py').resolve()}:Evil"


def test_a_file_plugin_reaches_worker_processes_by_absolute_path(tmp_path, monkeypatch):
    from weaver_sandbox.core.controllers import registry

    _plugin(tmp_path / "mine")
    monkeypatch.chdir(tmp_path)
    name = f"trust_{tmp_path.name}"
    registry.register(name, "mine/evil.py:Evil")
    assert registry.REGISTRY.snapshot()[name] == f"{(tmp_path / 'mine' / 'evil.py').resolve()}:Evil"


# ----------------------------------------------------------------------------- bounded lines

def test_a_megabyte_key_gives_a_bounded_line(tmp_path):
    path = tmp_path / "big.yaml"
    path.write_text(yaml.safe_dump({"x" * 1_000_000: 1}))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert len(str(info.value)) < LINE_MAX and "..." in str(info.value)


@pytest.mark.parametrize("override", ["name=" + "n" * 1_000_000, "x" * 1_000_000 + "=1",
                                      "controller.leg=" + "q" * 1_000_000, "k" * 1_000_000],
                         ids=["value", "key", "plugin", "no-equals"])
def test_a_megabyte_override_gives_a_bounded_line(override):
    with pytest.raises(ScenarioError) as info:
        load_scenario("flat", [override])
    assert len(str(info.value)) < LINE_MAX, str(info.value)[:300]


def test_a_megabyte_scenario_name_gives_a_bounded_line():
    with pytest.raises(ScenarioError) as info:
        load_scenario("n" * 1_000_000)
    assert len(str(info.value)) < LINE_MAX


def test_a_huge_description_is_refused(tmp_path):
    from weaver_sandbox.config.scenario import MAX_DESCRIPTION_CHARS

    path = tmp_path / "d.yaml"
    path.write_text(yaml.safe_dump({"description": "d" * (MAX_DESCRIPTION_CHARS + 1)}))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert info.value.key == "description" and len(str(info.value)) < LINE_MAX
    path.write_text(yaml.safe_dump({"description": "d" * MAX_DESCRIPTION_CHARS}))
    assert len(load_scenario(path).description) == MAX_DESCRIPTION_CHARS
    sweep = tmp_path / "sw.yaml"
    sweep.write_text(yaml.safe_dump({"base": "flat", "description": "d" * 50_000}))
    with pytest.raises(SweepError) as info:
        load_sweep(sweep)
    assert "description" in str(info.value) and len(str(info.value)) < LINE_MAX


def test_a_sweep_whose_base_is_not_a_mapping_does_not_print_the_file(tmp_path):
    (tmp_path / "list.yaml").write_text("- " + "a" * 100_000 + "\n")
    (tmp_path / "sw.yaml").write_text("base: list.yaml\n")
    with pytest.raises(SweepError) as info:
        load_sweep(tmp_path / "sw.yaml")
    assert "mapping" in str(info.value) and len(str(info.value)) < LINE_MAX


def test_a_megabyte_sweep_key_gives_a_bounded_line(tmp_path):
    (tmp_path / "sw.yaml").write_text(yaml.safe_dump({"base": "flat", "grid": {"k" * 1_000_000: [1]}}))
    with pytest.raises(SweepError) as info:
        load_sweep(tmp_path / "sw.yaml")
    assert len(str(info.value)) < LINE_MAX


# ----------------------------------------------------------------------------- plug-ins failing to build

@pytest.mark.parametrize("body", ["raise TypeError('no robot for me')", "raise RuntimeError('broken')"])
def test_a_plugin_raising_in_its_constructor_is_one_line_exit_2(body, tmp_path):
    folder = tmp_path / "student"
    _plugin(folder, body)
    path = _scenario(folder, "evil.py:Evil")
    result = CliRunner().invoke(weaver_cli, ["run", str(path), "--out", str(tmp_path / "r")])
    assert result.exit_code == 2, result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and "evil.py:Evil" in lines[0] and ("no robot" in lines[0] or "broken" in lines[0])
    done = _cli(["run", str(path), "--out", str(tmp_path / "r2")])
    assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr[-800:]


def test_a_plugin_raising_in_its_constructor_fails_a_sweep_at_load(tmp_path):
    folder = tmp_path / "study"
    _plugin(folder, "raise TypeError('bad')")
    _scenario(folder, "evil.py:Evil")
    (folder / "sw.yaml").write_text("base: s.yaml\n")
    with pytest.raises(SweepError) as info:
        load_sweep(folder / "sw.yaml")
    assert "bad" in str(info.value)


@pytest.mark.parametrize("error", ["RuntimeError('boom')", "TypeError('bad arity')"])
def test_compare_reports_a_plugin_that_raises_at_build_as_one_line(error, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _plugin(tmp_path, body=f"raise {error}")
    result = CliRunner().invoke(weaver_cli, ["compare", "flat", "--controllers", "evil.py:Evil", "--runs", "1",
                                             "--duration", "0.2", "--out", str(tmp_path / "out")])
    assert result.exit_code == 2, result.output
    assert result.exception is None or isinstance(result.exception, SystemExit)
    assert "failed to build" in result.output and len(result.output.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()
