"""Experiment helpers on synthetic runs: controller sets, seeds, aggregation, S_i, incline judgements,
the reproduction's plan and report (no simulation unless marked)."""

import json
import math

import numpy as np
import pytest

from weaver_sandbox.config.scenario import load_scenario
from weaver_sandbox.studies import batch
from weaver_sandbox.studies import experiments as ex
from weaver_sandbox.studies import reproduce as report
from weaver_sandbox.studies.batch.stats import segment_ranges
from weaver_sandbox.studies.batch.tables import fmt_stats, records_csv, summary_csv

# --- controller sets and seeds ---------------------------------------------------------------------


def test_controller_sets_parse_names_inclination_and_plugin_targets():
    sets = ex.parse_controller_sets("position, impedance+inclination ,my_ctrl.py:MyLeg + inclination,pkg.mod:Cls")
    assert [(s.leg, s.inclination) for s in sets] == [("position", False), ("impedance", True),
                                                       ("my_ctrl.py:MyLeg", True), ("pkg.mod:Cls", False)]
    assert sets[1].label == "impedance + inclination" and sets[1].key == "impedance+inclination"
    assert sets[2].slug == "my_ctrl_py_MyLeg_inclination"
    assert [s.key for s in ex.parse_controller_sets(None)] == list(ex.DEFAULT_SETS)
    assert ex.reference_set(sets).label == "position"
    assert ex.reference_set(ex.parse_controller_sets("impedance,position+inclination")).label == "impedance"


@pytest.mark.parametrize("bad, words", [("", "no controller set"), ("+inclination", "empty controller name"),
                                        ("position,position", "listed twice")])
def test_controller_sets_reject_bad_input(bad, words):
    with pytest.raises(batch.ExperimentInputError, match=words):
        ex.parse_controller_sets(bad)


def test_seeds_come_from_seed_sequence_children_and_do_not_depend_on_count():
    five = batch.derive_seeds(7, 5)
    assert five[:3] == batch.derive_seeds(7, 3)
    assert len(set(five)) == 5 and all(0 <= s < 2**63 for s in five)
    child = np.random.SeedSequence(7).spawn(2)[1]
    assert five[1] == int(child.generate_state(1, np.uint64)[0]) & (2**63 - 1)
    assert batch.derive_seeds(8, 1) != batch.derive_seeds(7, 1)
    with pytest.raises(ValueError):
        batch.derive_seeds(-1, 2)


def test_comparison_plan_pairs_seeds_across_sets_and_scenarios():
    sets = ex.parse_controller_sets("position,impedance+inclination")
    specs = ex.plan_comparison(["flat", "slope_10"], sets, 2, root_seed=3, duration_s=4.0,
                               extra=["gait.step_height_m=0.04"], scenario_names=["flat", "slope_10"])
    assert len(specs) == 8
    seeds = batch.derive_seeds(3, 2)
    for s in specs:
        assert s.seed == seeds[s.run_index]
        assert f"seed={s.seed}" in s.overrides and "duration_s=4.0" in s.overrides
        assert s.overrides[-1] == "gait.step_height_m=0.04"  # --set comes last, so it wins
    assert specs[0].out_dir == f"runs/flat/position/run1_seed{seeds[0]}"
    assert "controller.inclination=true" in specs[2].overrides
    placed = batch.place_specs(specs, "/tmp/out")
    assert str(placed[0].save_path) == f"/tmp/out/runs/flat/position/run1_seed{seeds[0]}"
    with pytest.raises(batch.ExperimentInputError, match="--runs"):
        ex.plan_comparison(["flat"], sets, 0)


def test_check_specs_names_the_bad_scenario_override_or_plugin():
    rs = batch.RunSpec
    batch.check_specs([rs("flat", ("controller.leg=impedance",))])
    for spec, words in [(rs("no_such_scenario"), "no_such_scenario"),
                        (rs("flat", ("terrain.angle_deg=3",)), "terrain.angle_deg"),
                        (rs("flat", ("controller.leg=nonexistent",)), "nonexistent"),
                        (rs("flat", ("controller.leg_params.bogus=1", "controller.leg=impedance")), "bogus")]:
        with pytest.raises(batch.ExperimentInputError, match=words):
            batch.check_specs([spec])


# --- synthetic records -------------------------------------------------------------------------------


def _series(n=200, dt=0.05, x=None, roll_amp=0.01, pitch_amp=0.02, power=70.0, feet=None, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(n) * dt
    pos = np.zeros((n, 3))
    pos[:, 0] = np.linspace(0.0, 1.0, n) if x is None else x
    rpy = np.zeros((n, 3))
    rpy[:, 0] = roll_amp * rng.standard_normal(n)
    rpy[:, 1] = pitch_amp * rng.standard_normal(n)
    fw = np.zeros((n, 6, 3)) if feet is None else feet
    return {"t_s": t, "body_pos_m": pos, "body_rpy_rad": rpy, "imu_roll_rad": rpy[:, 0], "imu_pitch_rad": rpy[:, 1],
            "servo_power_w": np.full(n, power), "foot_body_fk_m": np.tile([0.2, 0.2, -0.15], (n, 6, 1)),
            "foot_world_m": fw, "contact": np.ones((n, 6), bool)}


def _record(scenario="flat", overrides=(), label="position", status="completed", metrics=None, series=None,
            tag="", run_index=0, segments=None, segment_metrics=None):
    sc = load_scenario(scenario, list(overrides))
    spec = batch.RunSpec(scenario, tuple(overrides), label, run_index, sc.seed, tag, None)
    return batch.RunRecord(spec, sc, status, "", dict(metrics or {"status": status}), dict(segments or {}),
                        dict(segment_metrics or {}), series if series is not None else _series())


def test_metric_stats_sample_std_and_infinite_values_left_out():
    s = batch.metric_stats([1.0, 2.0, 3.0, "inf", None])
    assert s["mean"] == 2.0 and s["std"] == pytest.approx(1.0) and s["n"] == 3
    assert s["n_inf"] == 1 and s["n_missing"] == 1
    assert batch.metric_stats([5.0]) == {"mean": 5.0, "std": 0.0, "n": 1, "n_inf": 0, "n_missing": 0}
    assert batch.metric_stats(["inf"])["mean"] is None
    assert fmt_stats(batch.metric_stats([1.0, 3.0, "inf"])) == "2 +- 1.4 (+1 inf)"


def test_aggregate_groups_by_scenario_and_controller():
    recs = [_record(label="position", metrics={"cot": 10.0, "distance_m": 1.0}, status="completed"),
            _record(label="position", metrics={"cot": 14.0, "distance_m": 1.2}, status="stuck", run_index=1),
            _record(label="impedance + inclination", metrics={"cot": "inf", "distance_m": 0.0})]
    agg = batch.aggregate(recs)
    pos = agg["flat"]["position"]
    assert pos["n_runs"] == 2 and pos["statuses"] == {"completed": 1, "stuck": 1}
    assert pos["metrics"]["cot"]["mean"] == 12.0 and pos["metrics"]["cot"]["std"] == pytest.approx(math.sqrt(8))
    assert agg["flat"]["impedance + inclination"]["metrics"]["cot"]["n_inf"] == 1
    csv_text = summary_csv(agg)
    assert csv_text.splitlines()[1].startswith("flat,position,2,")


def test_variance_reduction_on_synthetic_runs_pooled_and_per_segment():
    # reference: roll std 0.02 everywhere; stabilised: std 0.01 in x < 0.5 and 0.02 beyond
    n = 4000
    ref = _record(label="position", series=_series(n, roll_amp=0.02, pitch_amp=0.04, seed=1),
                  segments={"A": (0.0, 0.5), "B": (0.5, 0.7), "C": (0.7, 0.85), "D": (0.85, 1.01)})
    s = _series(n, roll_amp=0.02, pitch_amp=0.04, seed=2)
    first = s["body_pos_m"][:, 0] < 0.5
    s["body_rpy_rad"][first, :2] *= 0.5
    imp = _record(label="imp", series=s, segments=ref.segments)
    table = batch.variance_reduction_table([ref, imp], "position")
    parts = table["flat"]["imp"]
    assert set(parts) == {"whole run", "A", "B", "C", "D", "B-D"}
    assert parts["A"]["s_roll_pct"] == pytest.approx(75.0, abs=4.0)  # 1 - 0.5^2
    assert parts["A"]["s_pitch_pct"] == pytest.approx(75.0, abs=4.0)
    assert parts["B-D"]["s_roll_pct"] == pytest.approx(0.0, abs=8.0)
    assert 0.0 < parts["whole run"]["s_roll_pct"] < 75.0


def test_segment_ranges_join_the_segments_after_the_first():
    r = segment_ranges({"A": (0.6, 2.4), "B": (2.4, 3.4), "C": (3.4, 4.2), "D": (4.2, 5.4)})
    assert r["B-D"] == (2.4, 5.4) and r["whole run"] is None
    assert "B-D" not in segment_ranges({"A": (0, 1), "B": (1, 2)})


def test_records_csv_has_one_row_per_run_with_metrics():
    recs = [_record(metrics={"status": "completed", "distance_m": 1.5, "cot": "inf"})]
    lines = records_csv(recs).splitlines()
    header = lines[0].split(",")
    assert header[:6] == ["scenario", "controller", "run", "seed", "tag", "status"]
    row = dict(zip(header, lines[1].split(","), strict=True))
    assert row["distance_m"] == "1.5" and row["cot"] == "inf" and row["status"] == "completed"


# --- incline judgements ------------------------------------------------------------------------------


def _walk(angle, status, x_end, label="position", run_index=0):
    n = 300
    x = np.linspace(0.0, x_end, n)
    return _record("incline_walk", [f"terrain.angle_deg={angle}"], label=label, status=status,
                   metrics={"status": status, "cot": 20.0, "duration_s": 20.0}, series=_series(n, x=x),
                   tag=f"walk:{angle}", run_index=run_index)


def _stand(angle, status, foot_dx, label="position"):
    n = 300
    feet = np.zeros((n, 6, 3))
    feet[:, :, 0] = np.linspace(0.0, -foot_dx, n)[:, None]
    return _record("incline_static", [f"terrain.angle_deg={angle}"], label=label, status=status,
                   metrics={"status": status}, series=_series(n, x=np.zeros(n), feet=feet), tag=f"static:{angle}")


def test_judge_walk_goal_or_enough_climb_without_failure():
    # incline_walk starts 0.8 m past the foot line: x is the climb from there
    assert ex.judge_walk(_walk(20, "goal_reached", 1.5))["success"]
    j = ex.judge_walk(_walk(20, "completed", 0.6))
    assert j["success"] and j["progress_m"] == pytest.approx(0.6)
    j = ex.judge_walk(_walk(20, "completed", 0.3))
    assert not j["success"] and "0.30 m" in j["reason"]
    j = ex.judge_walk(_walk(20, "stuck", 0.9))
    assert not j["success"] and j["reason"].startswith("stuck")


def test_judge_walk_counts_only_the_incline_part():
    rec = _record("slope_30", label="position", status="completed", metrics={"status": "completed"},
                  series=_series(300, x=np.linspace(0.0, 1.0, 300)), tag="edge:30")
    j = ex.judge_walk(rec)  # run-up 0.6 m: only 0.4 m of the 1.0 m are on the incline
    assert j["progress_m"] == pytest.approx(0.4) and not j["success"]


def test_judge_static_uses_foot_slip_and_status():
    assert ex.judge_static(_stand(30, "completed", 0.005))["success"]
    j = ex.judge_static(_stand(45, "completed", 0.3))
    assert not j["success"] and j["slip_m"] == pytest.approx(0.3) and j["slip_downhill_m"] == pytest.approx(0.3)
    assert not ex.judge_static(_stand(50, "fell", 0.0))["success"]


def test_incline_summary_limits_and_merged_repeats(tmp_path):
    recs = [_walk(10, "goal_reached", 1.5), _walk(20, "goal_reached", 1.5), _walk(30, "stuck", 0.1),
            _walk(30, "goal_reached", 1.5, run_index=1), _walk(35, "goal_reached", 1.5),
            _stand(30, "completed", 0.0), _stand(45, "completed", 0.4)]
    s = ex.incline_summary(recs)
    w = s["controllers"]["position"]["walk"]
    assert w["steepest_success_deg"] == 35.0 and w["all_up_to_deg"] == 20.0 and w["first_failure_deg"] == 30.0
    at30 = next(a for a in w["angles"] if a["angle_deg"] == 30.0)
    assert at30["n_runs"] == 2 and at30["n_success"] == 1 and not at30["success"]
    st = s["controllers"]["position"]["static"]
    assert st["steepest_success_deg"] == 30.0 and st["first_failure_deg"] == 45.0
    out = ex.write_incline(recs, tmp_path)
    assert json.loads((tmp_path / "incline.json").read_text())["controllers"]["position"]["walk"]["first_failure_deg"] \
        == 30.0
    assert (tmp_path / "incline.png").stat().st_size > 0 and "Walking up" in (tmp_path / "incline.md").read_text()
    assert out["criteria"]["static"]["max_slip_m"] == ex.STATIC_MAX_SLIP_M


@pytest.mark.parametrize("bad", ["10,x", "70", "10,10", ""])
def test_parse_angles_rejects_bad_lists(bad):
    with pytest.raises(batch.ExperimentInputError):
        ex.parse_angles(bad)


# --- comparison output from synthetic records ----------------------------------------------------------


def test_write_comparison_files_and_markdown(tmp_path):
    sets = ex.parse_controller_sets(None)
    recs = []
    for k in range(2):
        for cs, amp in ((sets[0], 0.02), (sets[1], 0.01)):
            recs.append(_record(label=cs.label, run_index=k, series=_series(400, roll_amp=amp, pitch_amp=amp, seed=k),
                                metrics={"status": "completed", "cot": 15.0 + k, "mean_power_w": 80.0,
                                         "mean_velocity_mps": 0.08, "distance_m": 1.6}))
    data = ex.write_comparison(recs, tmp_path, sets=sets, runs=2, root_seed=0)
    assert data["reference"] == "position"
    s = data["variance_reduction_pct"]["flat"]["impedance + inclination"]["whole run"]
    assert s["s_roll_pct"] == pytest.approx(75.0, abs=10.0)
    md = (tmp_path / "comparison.md").read_text()
    assert "reference (unstabilised) set **position**" in md and "15.5 +- 0.71" in md
    assert len((tmp_path / "comparison.csv").read_text().splitlines()) == 5
    assert {p.name for p in tmp_path.glob("*.png")} >= {"metrics_flat.png", "roll_pitch_flat.png",
                                                        "phase_planes_flat.png"}


# --- the reproduction: plan and report from synthetic records --------------------------------------------


def test_reproduction_plan_quick_and_full_counts():
    quick = report.plan_reproduction(report.ReproduceConfig.quick())
    tags = [s.tag for s in quick]
    assert tags.count("flat") == 2 and tags.count("testbed") == 4 and tags.count("testbed:repositioned") == 1
    assert {t for t in tags if t.startswith("walk:")} == {"walk:10", "walk:20", "walk:30"}
    assert len({(s.scenario, s.overrides) for s in quick}) == len(quick)  # every run once
    rep = next(s for s in quick if s.tag == "testbed:repositioned")
    assert "start.x_m=2.719" in rep.overrides and "goal.distance_m=2.781" in rep.overrides
    imp1 = next(s for s in quick if s.tag == "testbed" and s.label == "impedance + inclination")
    assert rep.seed == imp1.seed  # the position runs see the stones of impedance run 1
    full = report.plan_reproduction(report.ReproduceConfig.full_counts())
    ft = [s.tag for s in full]
    assert ft.count("flat") == 6 and ft.count("testbed") == 16 and ft.count("walk:20") == 6 and ft.count("walk:15") == 2
    assert report.ReproduceConfig.quick(runs=4).runs_testbed == 4


def _synthetic_reproduction():
    P, Imp = report.POSITION.label, report.IMPEDANCE.label
    recs = []
    for label, power in ((P, 80.0), (Imp, 85.0)):
        recs.append(_record("flat", label=label, tag="flat", metrics={"status": "completed", "mean_power_w": power,
                                                                       "mean_velocity_mps": 0.08, "cot": power / 5.5}))
    for a in (10, 20, 30):
        recs.append(_walk(a, "goal_reached" if a < 30 else "stuck", 1.5 if a < 30 else 0.1, label=P))
        recs.append(_walk(a, "goal_reached", 1.5, label=Imp))
    for r in recs:
        if r.spec.tag.startswith("walk:"):
            r.metrics["cot"] = 10.0 + float(r.spec.tag[5:]) * (2.0 if r.label == P else 1.0)
            r.metrics["mean_velocity_mps"] = 0.07
    recs += [_stand(30, "completed", 0.0, label=P), _stand(45, "completed", 0.5, label=P),
             _stand(30, "completed", 0.0, label=Imp), _stand(45, "completed", 0.01, label=Imp)]
    segs = {"A": (0.6, 2.4), "B": (2.4, 3.4), "C": (3.4, 4.2), "D": (4.2, 5.4)}
    n = 1200
    runs = [(Imp, "goal_reached", 0.0, 5.5, 0.01, "testbed"), (Imp, "goal_reached", 0.0, 5.5, 0.012, "testbed"),
            (P, "stuck", 0.0, 1.8, 0.03, "testbed"), (P, "stuck", 2.72, 4.6, 0.03, "testbed:repositioned")]
    for k, (label, status, x0, x_end, amp, tag) in enumerate(runs):
        series = _series(n, x=np.linspace(x0, x_end, n), roll_amp=amp, pitch_amp=amp, seed=k)
        seg_m = {s: {"duration_s": 5.0 if x0 < r[1] and x_end > r[0] else 0.0,
                     "cot": 30.0 if label == P else 15.0} for s, r in segs.items()}
        recs.append(_record("testbed", label=label, status=status, tag=tag, run_index=k, segments=segs,
                            segment_metrics=seg_m, series=series,
                            metrics={"status": status, "cot": 40.0 if label == P else 18.0,
                                     "torque_limit_hit_fraction": 0.0}))
    return recs


def test_report_from_synthetic_records_shows_paper_numbers_checks_and_figures(tmp_path):
    recs = _synthetic_reproduction()
    cfg = report.ReproduceConfig.quick()
    a = report.write_report(recs, cfg, tmp_path, wall_time_s=12.0)
    checks = {c["id"]: c["verdict"] for c in a["checks"]}
    # flat: power 35 % low (within a factor 2), CoT ratio 1.06 (> 1, off 1.19 by > 0.1); table V at 20 deg: 40 %
    # lower vs the paper's 85 %; S_i about 89 % everywhere: within 25 points of B-D's 88 / 74, not of A's 59 / 64
    assert checks == {"flat_table_iv": "partly", "flat_cot_ratio": "partly", "imp_walks_30": "yes",
                      "pos_fails_above_20": "yes", "imp_lower_cot_incline": "partly", "imp_stands_45": "yes",
                      "imp_testbed_end": "yes", "pos_testbed_stuck": "yes", "s_bd": "yes", "s_a_cot_a": "partly"}
    assert all(c["tolerance"] for c in a["checks"])
    assert a["table_v"]["cot_reduction_20deg_pct"] == pytest.approx(100 * (1 - 30 / 50))
    assert a["testbed"]["cot_reduction_A_pct"] == pytest.approx(50.0)
    md = (tmp_path / "report.md").read_text()
    for text in ("124.2 +- 8.5", "15.2 +- 1.25", "301.9 +- 148.35", "not possible", "58.51", "73.86", "54.3 %",
                 "85.1 %", "![Table IV](table_iv.png)", "fig12_testbed_cot.png", "fig13_phase_planes.png"):
        assert text in md, text
    assert "| partly |" not in md and "| **partly** |" in md
    a = report.analyse([r for r in recs if r.spec.tag != "testbed:repositioned"], cfg)
    assert next(c for c in a["checks"] if c["id"] == "s_bd")["verdict"] == "not tested"
    assert any("S_i in B-D is undefined" in e for e in a["explanations"])
    for name in ("table_iv.png", "table_v.png", "incline.png", "fig12_testbed_cot.png", "fig13_phase_planes.png"):
        assert (tmp_path / name).stat().st_size > 1000, name
    saved = json.loads((tmp_path / "reproduce.json").read_text())
    assert saved["paper"]["testbed"]["A"]["s_roll_pct"] == 58.51 and saved["config"]["runs_testbed_impedance"] == 3


def test_report_explains_a_direction_the_simulation_does_not_show(tmp_path):
    recs = [r for r in _synthetic_reproduction() if not (r.spec.tag == "walk:30" and r.label == "position")]
    recs.append(_walk(30, "goal_reached", 1.5, label=report.POSITION.label))
    recs = [r for r in recs if not (r.spec.tag == "static:45" and r.label == report.IMPEDANCE.label)]
    recs.append(_stand(45, "completed", 0.3, label=report.IMPEDANCE.label))
    a = report.analyse(recs, report.ReproduceConfig.quick())
    checks = {c["id"]: c["verdict"] for c in a["checks"]}
    assert checks["pos_fails_above_20"] == "no" and checks["imp_stands_45"] == "no"
    text = " ".join(a["explanations"])
    assert "position at 30 deg** walks" in text and "tan(30 deg) = 0.58" in text
    assert "atan(0.95) = 43.5 deg" in text  # the Coulomb bound with the scenario's friction x the foot's
    md = report.report_markdown(a, {})
    assert "Where the simulation differs, and the evidence" in md and "| **no** |" in md


# --- spawn on an incline (the static test depends on it) ---------------------------------------------------


def test_robot_is_set_down_aligned_with_an_incline():
    from weaver_sandbox.studies.runner import build_simulation, random_streams

    sc = load_scenario("incline_static", ["terrain.angle_deg=30"])
    robot = build_simulation(sc, random_streams(0))
    try:
        gt = robot.ground_truth()
    finally:
        robot.close()
    assert math.degrees(gt.body_rpy_rad[1]) == pytest.approx(-30.0, abs=1.0)  # nose up along the incline
    assert abs(gt.body_pos_m[0]) < 0.01 and gt.contact.all()  # no landing slide during the 0.5 s settle


def test_testbed_variance_reduction_pairs_runs_on_the_same_terrain():
    recs = [r for r in _synthetic_reproduction() if r.spec.tag.startswith("testbed")]
    segs = recs[0].segments
    n = 1200
    rough = _series(n, x=np.linspace(0.0, 5.5, n), roll_amp=0.05, pitch_amp=0.05, seed=9)  # another seed's stones
    recs.append(_record("testbed", ["seed=5"], label=report.IMPEDANCE.label, status="goal_reached", tag="testbed",
                        run_index=2, segments=segs, series=rough, metrics={"status": "goal_reached", "cot": 18.0}))
    tb = report.analyse_testbed(recs)
    assert tb["impedance_runs"] == 3 and tb["paired_impedance_runs"] == 2
    assert tb["variance_reduction_pct"]["B-D"]["s_roll_pct"] > 0  # same terrain: smoother than position
    assert tb["variance_reduction_all_pct"]["B-D"]["s_roll_pct"] < tb["variance_reduction_pct"]["B-D"]["s_roll_pct"]
