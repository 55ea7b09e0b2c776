"""Issue 15: the one YAML loader reads YAML 1.2 numbers and merge keys, and refuses what would hang
or crash it (alias bombs, deep nesting, recursive aliases, huge integers) with one bounded line."""

import time

import pytest
import yaml
from click.testing import CliRunner

from weaver_sandbox.cli import main
from weaver_sandbox.config.loader import ConfigError, load_yaml_text, read_yaml_mapping
from weaver_sandbox.config.scenario import load_scenario


def test_yaml_1_2_floats_without_a_dot_are_numbers():
    assert load_yaml_text("a: 1e-05\nb: 1e9\nc: -2E+3\nd: 1.5e-3\ne: 10\nf: '1e3'\n") == {
        "a": 1e-05, "b": 1e9, "c": -2000.0, "d": 1.5e-3, "e": 10, "f": "1e3"}
    # ... and with a dot but no sign in the exponent (YAML 1.1 read these as strings too)
    assert load_yaml_text("a: 1.5e0\nb: [-1.7e308, 1.7e308]\nc: .5e3\nd: 1.e3\ne: e5\nf: 1.5\n") == {
        "a": 1.5, "b": [-1.7e308, 1.7e308], "c": 500.0, "d": 1000.0, "e": "e5", "f": 1.5}
    sc = load_scenario("flat", ["duration_s=1e1", "command.forward_mps=5e-2"])
    assert sc.duration_s == 10.0 and sc.command.forward_mps == 0.05


def test_merge_keys_merge_and_explicit_keys_win_but_duplicates_are_refused():
    text = "base: &b {x: 1, y: 2}\nuse:\n  <<: *b\n  y: 3\n"
    assert load_yaml_text(text)["use"] == {"x": 1, "y": 3}
    with pytest.raises(yaml.YAMLError, match="duplicate key 'y'"):
        load_yaml_text("use:\n  y: 1\n  y: 2\n")


def _bomb(levels: int) -> str:
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x]"]
    for i in range(1, levels + 1):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]")
    return "\n".join(lines) + "\n"


def test_alias_bomb_is_refused_at_once(tmp_path):
    path = tmp_path / "bomb.yaml"
    path.write_text(_bomb(10))
    t0 = time.perf_counter()
    with pytest.raises(ConfigError, match="expands to more than") as err:
        read_yaml_mapping(path)
    assert time.perf_counter() - t0 < 5.0 and "\n" not in str(err.value)
    assert load_yaml_text(_bomb(2))["a2"][0][0][0] == "x"  # ordinary aliases still work


@pytest.mark.parametrize("text, problem", [
    ("a: " + "[" * 200 + "]" * 200 + "\n", "nested deeper than"),
    ("a: &r [1, *r]\n", "recursive alias"),
    ("a: " + "9" * 5000 + "\n", "line 1, column 4: .*an integer of 5000 digits"),
    ("[a]: 1\n", "line 1, column 1: .*a mapping key must be a plain value, not a list"),
    ("? [a, b]\n: 1\n", "a mapping key must be a plain value, not a list"),
    ("terrain:\n  {a: 1}: 1\n", "line 2, column 3: .*not a mapping"),
])
def test_hostile_files_are_one_bounded_line(tmp_path, text, problem):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=problem) as err:
        read_yaml_mapping(path)
    assert "\n" not in str(err.value) and len(str(err.value)) < 600


def test_hostile_scenario_through_the_cli_exits_2(tmp_path):
    path = tmp_path / "bomb.yaml"
    path.write_text("name: bomb\n" + _bomb(10))
    res = CliRunner().invoke(main, ["run", str(path), "--out", str(tmp_path / "out")])
    lines = [line for line in res.output.splitlines() if line.strip()]
    assert res.exit_code == 2 and len(lines) == 1 and "expands to more than" in lines[0], res.output
    res = CliRunner().invoke(main, ["run", "flat", "--set", "duration_s=" + "9" * 5000, "--out", str(tmp_path / "o")])
    assert res.exit_code == 2 and "Traceback" not in res.output and len(res.output) < 800, res.output


@pytest.mark.parametrize("command", [["run"], ["sweep"], ["compare"]])
def test_a_file_name_too_long_for_the_filesystem_is_one_short_line(tmp_path, command):
    """Before: OSError [Errno 36] File name too long, as a traceback."""
    name = str(tmp_path / ("a" * 300 + ".yaml"))
    res = CliRunner().invoke(main, [*command, name, "--out", str(tmp_path / "out")])
    lines = [line for line in res.output.splitlines() if line.strip()]
    assert res.exit_code == 2 and len(lines) == 1 and "Traceback" not in res.output, res.output
    assert "unusable path: File name too long" in lines[0] and len(lines[0]) < 500, lines[0]
