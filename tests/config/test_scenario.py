"""Scenario files: built-ins load, bad input gives one line naming file, key and problem, overrides
are validated like the file, and a resolved dump loads back to an equal scenario."""

import math
import subprocess
import sys

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from weaver_sandbox.config.listing import list_scenarios
from weaver_sandbox.config.scenario import (
    SCENARIO_DIR,
    Scenario,
    ScenarioError,
    load_scenario,
    validate_scenario,
)
from weaver_sandbox.sim.terrain import available as terrain_types

BUILTIN = sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))
REQUIRED = {"flat", "slope_10", "slope_20", "slope_30", "incline_static", "testbed", "rubble"}


def test_required_scenarios_exist_with_descriptions():
    rows = dict(list_scenarios())
    assert REQUIRED <= set(rows)
    assert all(desc and not desc.startswith("INVALID") and "\n" not in desc for desc in rows.values())


@pytest.mark.parametrize("name", BUILTIN)
def test_builtin_scenario_loads(name):
    s = load_scenario(name)
    assert s.name == name
    assert s == load_scenario(SCENARIO_DIR / f"{name}.yaml")  # bare name and path agree
    assert s.sim.substeps * s.sim.control_rate_hz == pytest.approx(s.sim.physics_rate_hz)


def test_builtin_scenarios_say_what_they_test():
    slopes = {n: load_scenario(n) for n in ("slope_10", "slope_20", "slope_30")}
    for n, s in slopes.items():
        assert s.terrain.type == "slope" and s.terrain.angle_deg == float(n.split("_")[1])
        assert s.terrain.heading_deg == 0.0 and s.command.forward_mps > 0 and s.goal.distance_m >= 2.0
        # the goal lies on the incline: after the run-up, within its horizontal run
        run = s.terrain.length_m * math.cos(s.terrain.angle_rad)
        assert s.terrain.run_up_m < s.goal.distance_m < s.terrain.run_up_m + run
    static = load_scenario("incline_static")
    assert (static.command.forward_mps, static.command.lateral_mps, static.command.yaw_rate_deg_s) == (0, 0, 0)
    assert static.terrain.run_up_m < -0.5  # the robot stands on the incline, not before it
    assert static.termination.stuck_time_s > static.duration_s
    assert load_scenario("testbed").terrain.type == "testbed"
    assert load_scenario("rubble").terrain.type == "rubble"
    flat = load_scenario("flat")
    assert (flat.gait.pattern, flat.command.forward_mps, flat.controller.leg) == ("tripod", 0.1, "position")


def test_degrees_are_converted_by_accessors():
    s = load_scenario("slope_20", ["terrain.heading_deg=-90", "start.yaw_deg=45", "command.yaw_rate_deg_s=10",
                                   "sim.imu.bias_deg=[1.0, -2.0]", "termination.max_tilt_deg=30"])
    assert s.terrain.angle_rad == pytest.approx(math.pi / 9)
    assert s.terrain.heading_rad == pytest.approx(-math.pi / 2)
    assert s.start.yaw_rad == pytest.approx(math.pi / 4)
    assert s.command.yaw_rate_rad_s == pytest.approx(math.radians(10))
    assert s.sim.imu.bias_rad == pytest.approx((math.radians(1), math.radians(-2)))
    assert s.sim.imu.noise_std_rad == pytest.approx(math.radians(0.1))
    assert s.termination.max_tilt_rad == pytest.approx(math.pi / 6)
    assert (s.sim.substeps, s.sim.control_dt_s) == (30, pytest.approx(1 / 38))


# ------------------------------------------------------------------------------- bad input table

SLOPE = "name: bad\nterrain: {type: slope, angle_deg: 20}\n"

BAD_FILES = [
    # (file text, dotted key, problem fragment)
    ("name: bad\ncolour: red\n", "colour", "unknown key"),
    ("name: bad\nterrain: {type: slope, angel_deg: 5}\n", "terrain.angel_deg", "did you mean 'angle_deg'"),
    ("name: bad\nduration_s: long\n", "duration_s", "must be a number (got 'long')"),
    ("name: bad\nseed: 1.5\n", "seed", "must be an integer (got 1.5)"),
    ("name: bad\ncontroller: {inclination: 3}\n", "controller.inclination", "must be true or false"),
    ("name: bad\nstart: 5\n", "start", "must be a mapping (got 5)"),
    ("name: bad\nduration_s: -5\n", "duration_s", "must be > 0 (got -5)"),
    ("name: bad\nterrain: {type: flat, friction: .nan}\n", "terrain.friction", "must be a finite number (got nan)"),
    ("name: bad\nstart: {x_m: .inf}\n", "start.x_m", "must be a finite number (got inf)"),
    ("name: bad\nterrain: {type: slope, angle_deg: 75}\n", "terrain.angle_deg", "must be <= 60 (got 75)"),
    ("name: bad\nterrain: {type: slope, angle_deg: -1}\n", "terrain.angle_deg", "must be >= 0 (got -1)"),
    ("name: bad\nsim: {physics_rate_hz: 1000}\n", "sim.control_rate_hz", "integer multiple"),
    ("name: bad\nsim: {physics_rate_hz: 1140, control_rate_hz: 39}\n", "sim.control_rate_hz", "integer multiple"),
    ("name: bad\nterrain: {type: lava}\n", "terrain.type", "unknown terrain type 'lava'"),
    ("name: bad\nterrain: {friction: 1.0}\n", "terrain.type", "required key missing"),
    ("name: bad\ngait: {pattern: custom}\n", "gait.phase_offsets", "required when pattern is custom"),
    ("name: bad\ngait: {pattern: custom, duty_factor: 0.6, phase_offsets: [0, 0.5, 0, 0.5, 0]}\n",
     "gait.phase_offsets", "must have exactly 6 items (got 5)"),
    ("name: bad\ngait: {pattern: custom, duty_factor: 0.6, phase_offsets: [0, 0.5, 1.0, 0.5, 0, 0.5]}\n",
     "gait.phase_offsets.2", "must be < 1 (got 1)"),
    ("name: bad\ngait: {pattern: tripod, phase_offsets: [0, 0.5, 0, 0.5, 0, 0.5]}\n", "gait.phase_offsets",
     "only allowed with pattern custom"),
    ("name: bad\ngait: {pattern: gallop}\n", "gait.pattern", "must be one of"),
    ("name: bad\ncontroller: {leg: ''}\n", "controller.leg", "must not be empty"),
    ("name: bad\ncontroller: {leg: '  '}\n", "controller.leg", "must not be blank"),
    ("name: bad\ncontroller: {leg: impedance, leg_params: {c_virt: .nan}}\n", "controller.leg_params", "c_virt"),
    ("name: bad\nsim: {imu: {bias_deg: [0.1]}}\n", "sim.imu.bias_deg", "exactly 2 items"),
    ("name: bad\nsim: {servo: {p_gain: 850.0}}\n", "sim.servo.p_gain", "must be an integer (got 850.0)"),
    ("name: bad\nterrain: {type: blocks, min_height_m: 0.2, max_height_m: 0.1}\n", "terrain.max_height_m",
     "min_height_m"),
    ("name: bad\nterrain: {type: rubble, density: 300, length_m: 5}\n", "terrain.density", "stones (limit 400)"),
    ("name: bad\nterrain: {type: slope, angle_deg: 30, run_up_m: -5}\n", "terrain.run_up_m", "beyond the incline"),
    ("name: bad\ngoal: {distance_m: 0}\n", "goal.distance_m", "must be > 0"),
    ("name: 'a b'\n", "name", "letters, digits"),
    ("name: bad\nterrain:\n  type: flat\n friction: 1\n", "line 4, column 2", "YAML syntax error"),
    ("name: bad\nseed: 1\nseed: 2\n", "line 3, column 1", "duplicate key 'seed'"),
    ("- flat\n- slope\n", "", "top level must be a mapping"),
    ("", "", "file is empty"),
]


def _assert_one_line(err: ScenarioError, file: str, key: str, fragment: str) -> None:
    text = str(err)
    assert "\n" not in text
    assert text.startswith(f"{file}: ")
    if key:
        assert f" {key}: " in text, text
    assert fragment in text, text


@pytest.mark.parametrize(("text", "key", "fragment"), BAD_FILES,
                         ids=[f"{k or 'file'}:{f}"[:40] for _, k, f in BAD_FILES])
def test_bad_file_gives_one_line_naming_file_key_problem(tmp_path, monkeypatch, text, key, fragment):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "scen.yaml").write_text(text)
    with pytest.raises(ScenarioError) as info:
        load_scenario("scen.yaml")
    _assert_one_line(info.value, "scen.yaml", key, fragment)


def test_missing_files(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ScenarioError) as info:
        load_scenario("nowhere/x.yaml")
    _assert_one_line(info.value, "nowhere/x.yaml", "", "no such file")
    with pytest.raises(ScenarioError) as info:
        load_scenario("no_such_scenario")
    assert "no such built-in scenario" in str(info.value) and "flat" in str(info.value)  # lists the built-ins


def test_all_problems_of_a_file_are_reported_on_one_line(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "two.yaml").write_text("name: two\nduration_s: -1\nterrain: {type: slope, angle_deg: 90}\n")
    with pytest.raises(ScenarioError) as info:
        load_scenario("two.yaml")
    err = info.value
    assert [k for k, _ in err.problems] == ["duration_s", "terrain.angle_deg"]
    assert (err.key, err.problem) == ("duration_s", "must be > 0 (got -1)")
    assert "\n" not in str(err)


BAD_OVERRIDES = [
    ("terrain.angle_deg", "override 'terrain.angle_deg'", "must look like key.path=value"),
    ("=5", "override '=5'", "must look like key.path=value"),
    ("terrain..angle_deg=5", "override 'terrain..angle_deg=5'", "bad key"),
    ("terrain.angel_deg=25", "terrain.angel_deg", "unknown key"),
    ("terrain.angle_deg=75", "terrain.angle_deg", "must be <= 60 (got 75)"),
    ("terrain.angle_deg=steep", "terrain.angle_deg", "must be a number (got 'steep')"),
    ("terrain.angle_deg=.nan", "terrain.angle_deg", "finite"),
    ("terrain.angle_deg=[1", "terrain.angle_deg", "not valid YAML"),
    ("name.first=1", "name", "not a mapping"),
    ("sim.imu.bias_deg.5=1", "sim.imu.bias_deg.5", "no list item 5"),
    ("sim.control_rate_hz=50", "sim.control_rate_hz", "integer multiple"),
    ("terrain.type=blocks", "terrain.angle_deg", "unknown key"),  # slope fields do not fit a blocks terrain
]


@pytest.mark.parametrize(("override", "key", "fragment"), BAD_OVERRIDES, ids=[o for o, _, _ in BAD_OVERRIDES])
def test_bad_override_is_reported_like_a_bad_file(override, key, fragment):
    with pytest.raises(ScenarioError) as info:
        load_scenario("slope_30", [override])  # writes terrain.angle_deg, a slope-only key
    text = str(info.value)
    assert "\n" not in text and text.split(": ")[0].endswith("slope_30.yaml")
    assert f"{key}: " in text and fragment in text, text


def test_override_that_breaks_a_value_names_the_override():
    with pytest.raises(ScenarioError) as info:
        load_scenario("slope_20", ["terrain.angle_deg=75"])
    assert "(set by override 'terrain.angle_deg=75')" in str(info.value)


def test_overrides_are_applied_in_order_and_validated():
    s = load_scenario("slope_20", ["terrain.angle_deg=25", "seed=7", "goal.distance_m=null", "terrain.angle_deg=26",
                                   "sim.imu.bias_deg.1=0.5", "controller.leg_params={c_virt_n_per_m: 900}"])
    assert s.terrain.angle_deg == 26.0 and s.seed == 7 and s.goal.distance_m is None
    assert s.sim.imu.bias_deg == [0.0, 0.5] and s.controller.leg_params == {"c_virt_n_per_m": 900}
    # a whole section may be replaced, including the terrain type
    t = load_scenario("flat", ["terrain={type: testbed, movable_fraction: 0.1}"])
    assert t.terrain.type == "testbed" and t.terrain.movable_fraction == 0.1
    assert load_scenario("flat", "seed=3").seed == 3  # one override as a plain string
    # the file on disk is untouched
    assert load_scenario("slope_20").terrain.angle_deg == 20.0


def test_override_may_set_keys_the_file_leaves_to_defaults(tmp_path):
    path = tmp_path / "minimal.yaml"
    path.write_text("description: only defaults\n")
    s = load_scenario(path, ["termination.stuck_time_s=3", "terrain.friction=0.6"])
    assert s.name == "minimal"  # defaults to the file stem
    assert s.termination.stuck_time_s == 3.0 and s.terrain.friction == 0.6 and s.terrain.type == "flat"


# ------------------------------------------------------------------------------------ round trip


@pytest.mark.parametrize("name", BUILTIN)
def test_dump_and_load_round_trip(tmp_path, name):
    s = load_scenario(name, ["seed=11"])
    path = s.dump_resolved(tmp_path / "out" / "resolved.yaml")
    again = load_scenario(path)
    assert again == s
    assert again.to_yaml() == s.to_yaml()


def test_dump_is_fully_resolved(tmp_path):
    path = tmp_path / "m.yaml"
    path.write_text("name: m\n")
    data = yaml.safe_load(load_scenario(path).to_yaml())
    assert set(data) == set(Scenario.model_fields)
    assert data["terrain"] == {"friction": 1.0, "type": "flat"}
    assert data["sim"]["servo"] == {"p_gain": 850, "i_gain": 0, "d_gain": 0, "current_noise_a": 0.01}
    assert data["gait"]["duty_factor"] is None


@settings(max_examples=60, deadline=None)
@given(angle=st.floats(0, 60), heading=st.floats(-360, 360), speed=st.floats(-0.5, 0.5),
       seed=st.integers(0, 2**63 - 1), friction=st.floats(0.01, 3.0))
def test_round_trip_is_exact_for_any_valid_value(angle, heading, speed, seed, friction):
    s = validate_scenario({"name": "h", "seed": seed, "command": {"forward_mps": speed},
                           "terrain": {"type": "slope", "angle_deg": angle, "heading_deg": heading,
                                       "friction": friction, "run_up_m": 0.5}})
    assert validate_scenario(yaml.safe_load(s.to_yaml())) == s


def test_validated_scenario_is_immutable():
    s = load_scenario("flat")
    with pytest.raises(Exception):  # noqa: B017 -- pydantic's frozen-instance error
        s.seed = 3


def test_every_registered_terrain_type_validates_by_name():
    for t in terrain_types():
        assert validate_scenario({"name": "t", "terrain": {"type": t}}).terrain.type == t


def test_scenario_module_does_not_import_pybullet():
    code = ("import sys, weaver_sandbox.config.scenario as s; s.load_scenario('testbed'); "
            "print('pybullet' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


# ------------------------------------------------------------------- plug-in files next to a scenario

PLUGIN = '''
from dataclasses import dataclass


@dataclass(frozen=True)
class P:
    depth_m: float = 0.01


class {cls}:
    kind = "leg"
    Params = P

    def __init__(self, params, *, robot, dt_s, rng):
        self.params = params
'''


def _student_folder(root, cls="NearLeg"):
    folder = root / "student"
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "near.py").write_text(PLUGIN.format(cls=cls))
    (folder / "walk.yaml").write_text(f"description: own leg\ncontroller: {{leg: near.py:{cls}}}\n")
    return folder


def test_a_relative_plugin_file_in_a_scenario_is_found_next_to_the_scenario(tmp_path, monkeypatch):
    from weaver_sandbox.core.controllers import stack_from_scenario

    folder = _student_folder(tmp_path)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)  # the working directory has no near.py
    s = load_scenario(tmp_path / "student" / "walk.yaml")
    assert s.controller.leg == f"{(folder / 'near.py').resolve()}:NearLeg"
    assert type(stack_from_scenario(s, dt_s=1 / 38).leg).__name__ == "NearLeg"
    # the resolved dump, written into a results folder, names the same file by its absolute path: outside
    # the results folder, so it is refused unless the caller trusts the plug-in's folder (issue 15)
    dumped = s.dump_resolved(tmp_path / "results" / "run" / "scenario.yaml")
    with pytest.raises(ScenarioError, match="outside"):
        load_scenario(dumped)
    again = load_scenario(dumped, plugin_roots=[folder])
    assert again == s and again.to_yaml() == s.to_yaml()
    assert type(stack_from_scenario(again, dt_s=1 / 38).leg).__name__ == "NearLeg"


def test_a_relative_plugin_file_given_as_override_is_taken_from_the_working_directory(tmp_path, monkeypatch):
    folder = _student_folder(tmp_path, "CwdLeg")
    monkeypatch.chdir(folder)
    s = load_scenario("flat", ["controller.leg=near.py:CwdLeg"])
    assert s.controller.leg == f"{(folder / 'near.py').resolve()}:CwdLeg"
    s = load_scenario("flat", ["controller={leg: near.py:CwdLeg, inclination: true}"])
    assert s.controller.leg == f"{(folder / 'near.py').resolve()}:CwdLeg" and s.controller.inclination
    # the file's own relative target is still taken from the file's folder, also under other overrides
    monkeypatch.chdir(tmp_path)
    s = load_scenario(folder / "walk.yaml", ["controller.leg_params.depth_m=0.02"])
    assert s.controller.leg == f"{(folder / 'near.py').resolve()}:CwdLeg"


@pytest.mark.parametrize("leg", ["impedance", "weaver_sandbox.core.controllers.position:PositionLegController",
                                 "ABSOLUTE"])
def test_names_module_targets_and_absolute_paths_are_kept_as_written(leg, tmp_path):
    if leg == "ABSOLUTE":
        leg = f"{(_student_folder(tmp_path, 'AbsLeg') / 'near.py').resolve()}:AbsLeg"
    assert load_scenario("flat", [f"controller.leg={leg}"]).controller.leg == leg


@pytest.mark.parametrize(("override", "key", "problem"), [
    ("controller.leg=lava", "controller.leg", "unknown controller plug-in 'lava'"),
    ("controller.leg=none", "controller.leg", "is a posture plug-in, expected a leg plug-in"),
    ("controller.leg_params.c_virt=900", "controller.leg_params.c_virt", "did you mean 'c_virt_n_per_m'?"),
    ("controller.leg_params.c_virt_n_per_m=stiff", "controller.leg_params.c_virt_n_per_m", "must be a number"),
    ("controller.inclination_params.k_p9=1", "controller.inclination_params", "inclination is off"),
    ("controller={inclination: true, inclination_params: {k_p9: 1}}", "controller.inclination_params.k_p9",
     "unknown parameter 'k_p9' of posture plug-in 'inclination'"),
])
def test_plugin_names_and_params_are_checked_at_load(override, key, problem):
    with pytest.raises(ScenarioError) as info:
        load_scenario("rubble" if "leg_params" in override else "flat", [override])
    assert info.value.key == key and problem in info.value.problem, str(info.value)
    assert "\n" not in str(info.value) and f"(set by override {override!r})" in str(info.value)
