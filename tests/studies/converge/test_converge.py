"""Engine keys of ``sim`` (solver iterations, ERP/CFM, profile), sim.engine, and ``weaver converge``."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from weaver_sandbox.config.scenario import ScenarioError, load_scenario
from weaver_sandbox.config.sections import Sim
from weaver_sandbox.sim.engine import BULLET_DEFAULTS, PROFILES, EngineSettings, configure_engine
from weaver_sandbox.studies import converge as study
from weaver_sandbox.studies.converge.analysis import choose_fast, compare_metric


def test_defaults_are_pybullets_own():
    sim = Sim()
    assert sim.profile is None
    assert sim.engine == BULLET_DEFAULTS == EngineSettings(50, 0.2, 0.08, 0.2, 0.0)
    assert sim.physics_rate_hz == 1140.0 and sim.substeps == 30


def test_reference_profile_equals_the_defaults():
    plain = load_scenario("flat").sim
    ref = load_scenario("flat", ["sim.profile=reference"]).sim
    assert ref.model_dump(exclude={"profile"}) == plain.model_dump(exclude={"profile"})


def test_fast_profile_wins_over_the_files_rate():
    sim = load_scenario("testbed", ["sim.physics_rate_hz=570", "sim.profile=fast"]).sim  # a rate written
    preset = PROFILES["fast"]
    assert sim.physics_rate_hz == preset["physics_rate_hz"]
    assert sim.solver_iterations == preset["solver_iterations"]
    assert sim.substeps == round(preset["physics_rate_hz"] / 38.0)
    assert sim.engine == EngineSettings(**{k: v for k, v in preset.items() if k != "physics_rate_hz"})


def test_every_profile_is_a_valid_sim():
    for name in PROFILES:
        Sim.model_validate({"profile": name})


def test_keys_without_profile_are_taken_as_written():
    sim = load_scenario("flat", ["sim.solver_iterations=20", "sim.contact_erp=0.1", "sim.global_cfm=1e-5"]).sim
    assert sim.engine == EngineSettings(20, 0.2, 0.1, 0.2, 1e-5)


@pytest.mark.parametrize(("override", "words"), [
    ("sim.profile=turbo", ["sim", "'turbo'", "unknown", "reference, fast"]),
    ("sim.profile=3", ["sim", "unknown"]),
    ("sim.solver_iterations=0", ["sim.solver_iterations", ">= 1"]),
    ("sim.solver_iterations=2.5", ["sim.solver_iterations"]),
    ("sim.contact_erp=1.5", ["sim.contact_erp", "<= 1"]),
    ("sim.global_cfm=-1", ["sim.global_cfm", ">= 0"]),
])
def test_bad_values_are_one_line(override, words):
    with pytest.raises(ScenarioError) as info:
        load_scenario("flat", [override])
    text = str(info.value)
    assert "\n" not in text.strip() and "flat.yaml" in text
    for w in words:
        assert w in text


class _Client:
    def __init__(self):
        self.calls = []

    def setPhysicsEngineParameter(self, **kw):  # noqa: N802 (PyBullet's name)
        self.calls.append(kw)


def test_configure_engine_sets_every_parameter_once():
    c = _Client()
    assert configure_engine(c) == BULLET_DEFAULTS
    assert c.calls == [{"numSolverIterations": 50, "erp": 0.2, "contactERP": 0.08, "frictionERP": 0.2,
                        "globalCFM": 0.0}]
    configure_engine(c, EngineSettings(solver_iterations=7))
    assert c.calls[-1]["numSolverIterations"] == 7


def test_plan_runs_the_reference_reps_times_and_others_once():
    grid, cases = study.settings(quick=True), study.cases(quick=True)
    specs = study.plan_study(grid, cases, reps=3, max_duration_s=1.0)
    repeated = sum(c.kind in ("flat", "testbed") for c in cases)
    assert len(specs) == len(cases) * len(grid) + 2 * repeated
    assert all("duration_s=1.0" in s.overrides for s in specs)
    rate = [s for s in specs if s.tag.startswith("380 Hz|")]
    assert rate and all("sim.physics_rate_hz=380" in s.overrides for s in rate)
    seeds_ref = {s.seed for s in specs if s.tag.startswith("reference|")}
    assert len(seeds_ref) == 3 and {s.seed for s in rate} <= seeds_ref


def test_full_grid_has_the_issue_axes():
    axes = {(s.axis, s.value) for s in study.settings()}
    assert {("physics_rate_hz", v) for v in (570.0, 380.0, 228.0)} <= axes
    assert ("solver_iterations", 10) in axes
    assert any(a == "contact_erp" for a, _ in axes) and any(a == "global_cfm" for a, _ in axes)


def test_a_metric_holds_within_tolerance_or_spread():
    assert compare_metric(1.02, 1.0, {"mean": 1.0, "std": 0.0})["holds"]
    assert not compare_metric(1.05, 1.0, {"mean": 1.0, "std": 0.01})["holds"]
    assert compare_metric(1.05, 1.0, {"mean": 1.0, "std": 0.06})["holds"]  # smaller than the spread
    assert compare_metric(None, None, {})["holds"] and not compare_metric(1.0, None, {})["holds"]


def test_fast_is_the_coarsest_setting_that_holds_and_is_faster():
    def row(name, hz, it, holds, speedup):
        return {"name": name, "axis": "combined", "keys": {"physics_rate_hz": hz, "solver_iterations": it},
                "holds": holds, "speedup": speedup, "worst_rel": 0.01}

    rows = [row("a", 570.0, 50, True, 1.8), row("b", 228.0, 50, False, 3.5), row("c", 380.0, 20, True, 2.4),
            row("d", 1140.0, 20, True, 1.0)]
    assert choose_fast(rows)["setting"] == "c"
    assert choose_fast([rows[1], rows[3]]) is None


@pytest.mark.slow
def test_converge_quick_cli(tmp_path):
    from weaver_sandbox.cli import main

    out = tmp_path / "conv"
    res = CliRunner().invoke(main, ["converge", "--quick", "--reps", "2", "--max-duration", "1",
                                    "--workers", "2", "--out", str(out)])
    assert res.exit_code == 0, res.output
    a = json.loads((out / "converge.json").read_text())
    assert [r["name"] for r in a["settings"]][0] == "reference"
    assert a["settings"][0]["holds"] and a["settings"][0]["worst_rel"] == 0.0
    assert (out / "converge_physics_rate_hz.png").stat().st_size > 0 and "summary" in a["figures"]


def test_converge_rejects_bad_options():
    from weaver_sandbox.cli import main

    res = CliRunner().invoke(main, ["converge", "--quick", "--reps", "1"])
    assert res.exit_code == 2 and "--reps" in res.output


def test_reproduce_names_its_profile():
    from weaver_sandbox.studies.reproduce.plan import ReproduceConfig, plan_reproduction

    cfg = ReproduceConfig.quick()
    assert cfg.as_dict()["profile"] == "reference"
    fast = plan_reproduction(ReproduceConfig(profile="fast"))
    assert all(s.overrides[-1] == "sim.profile=fast" or "sim.profile=fast" in s.overrides for s in fast)


def test_validation_interleaves_both_profiles_on_the_same_seeds():
    from weaver_sandbox.studies.converge.validate import plan_validation

    specs = plan_validation()
    ref, fast = specs[0::2], specs[1::2]
    assert all("sim.profile=reference" in s.overrides for s in ref)
    assert all("sim.profile=fast" in s.overrides for s in fast)
    assert [(s.tag, s.seed, s.label) for s in ref] == [(s.tag, s.seed, s.label) for s in fast]


def test_performance_block_from_a_study():
    from weaver_sandbox.studies.converge import readme as perf

    row = {"name": "reference", "axis": "reference", "keys": {}, "worst_rel": 0.0, "speedup": 1.0, "holds": True,
           "metrics": {"flat_position": {"cot": {"rel": 0.0, "holds": True}}}, "verdicts": {}, "statuses": {}}
    fast = dict(row, name="380 Hz", axis="physics_rate_hz", keys={"physics_rate_hz": 380.0}, worst_rel=0.01,
                speedup=2.5)
    a = {"config": {"reps": 3, "root_seed": 0}, "n_runs": 10, "tolerance": 0.03, "settings": [row, fast],
         "fast": {"setting": "380 Hz", "speedup": 2.5}}
    block = perf.performance_block(a)
    assert block.startswith(perf.BEGIN) and block.endswith(perf.END)
    assert "| 380 Hz | 10 | 50 | 1.0 % |" in block and "**380 Hz**" in block
    text = f"intro\n{perf.BEGIN}\nold\n{perf.END}\nrest"
    assert perf.replace_if_marked(text, block) == f"intro\n{block}\nrest"
    assert perf.replace_if_marked("no markers", block) == "no markers"
