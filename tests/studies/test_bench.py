"""`weaver bench --json`: the documented keys, every figure a median over rounds with its spread, a bare
replay identical to the full run, a full stack that costs more than bare stepping, parts that add up to the
measured tick, and profiles timed side by side (one more entry of PROFILES is one more profile)."""

import json

import pytest
from click.testing import CliRunner

from weaver_sandbox.cli import main
from weaver_sandbox.studies import bench as bm
from weaver_sandbox.studies.bench_parts import PARTS


def _is_spread(s, n):
    return (set(s) == {"median", "min", "max", "q1", "q3", "values"} and len(s["values"]) == n
            and s["min"] <= s["q1"] <= s["median"] <= s["q3"] <= s["max"])


def test_spread_is_median_quartiles_and_range():
    s = bm.spread([3.0, 1.0, 2.0, 10.0, 4.0])
    assert (s["median"], s["min"], s["max"], s["q1"], s["q3"]) == (3.0, 1.0, 10.0, 2.0, 4.0)
    assert bm.spread([2.5])["median"] == bm.spread([2.5])["q1"] == 2.5


def test_bench_json_has_the_documented_keys_and_consistent_numbers():
    res = CliRunner().invoke(main, ["bench", "--seconds", "1.5", "--repeats", "2", "--json"])
    assert res.exit_code == 0, res.output
    r = json.loads(res.output)
    assert list(r) == list(bm.RESULT_KEYS) and list(r["profiles"]) == list(bm.PROFILES)
    assert r["ticks"] == 57 and r["scenario"] == "flat" and r["repeats"] == 2
    p = r["profiles"]["reference"]
    assert list(p) == list(bm.PROFILE_KEYS) and p["physics_steps_per_tick"] == 30 and p["overrides"] == []
    for part in ("bare", "full"):
        assert all(_is_spread(p[part][k], 2) for k in ("ms_per_tick", "wall_ms_per_tick", "rtf", "rtf_cpu"))
        assert p[part]["ms_per_tick"]["min"] > 0 and p[part]["rtf"]["min"] > 0
    assert _is_spread(p["overhead_ratio"], 2) and _is_spread(p["overhead_ratio_wall"], 2)
    assert p["replay_identical"] is True  # bare stepping did the same physics as the full run
    assert p["overhead_ratio"]["median"] > 1.0
    assert p["meets_goal"] == (p["overhead_ratio"]["median"] <= bm.GOAL_RATIO)
    assert r["full_rtf_ratio_to_first"]["reference"]["values"] == [1.0, 1.0]
    ms = p["parts_ms_per_tick"]
    assert list(ms) == list(PARTS) == list(p["parts_ratio_to_bare"])
    assert ms["controller"] >= ms["gait"] + ms["ik"] and ms["sim_step"] > ms["controller"]
    # physics dominates the tick; the parts measured separately come close to the full stack's tick
    counted = sum(ms[k] for k in ("sim_step", "read", "controller", "write_goal", "ground_truth", "record",
                                  "termination", "metrics", "other"))
    assert 0.6 < counted / p["full"]["ms_per_tick"]["median"] < 1.6


def test_a_second_profile_is_one_entry_and_is_timed_side_by_side(monkeypatch):
    monkeypatch.setattr(bm, "PROFILES", {"reference": {}})
    monkeypatch.setitem(bm.PROFILES, "half_rate", {"sim.physics_rate_hz": "570"})
    res = CliRunner().invoke(main, ["bench", "--seconds", "1", "--repeats", "1", "--json"])
    assert res.exit_code == 0, res.output
    r = json.loads(res.output)
    assert list(r["profiles"]) == ["reference", "half_rate"]
    half = r["profiles"]["half_rate"]
    assert half["overrides"] == ["sim.physics_rate_hz=570"] and half["physics_steps_per_tick"] == 15
    assert half["replay_identical"] is True and r["full_rtf_ratio_to_first"]["half_rate"]["median"] > 0
    text = CliRunner().invoke(main, ["bench", "--seconds", "1", "--repeats", "1", "--profile", "half_rate"])
    assert text.exit_code == 0 and "profile half_rate (sim.physics_rate_hz=570)" in text.output
    assert "profile reference" not in text.output and "IQR" in text.output


@pytest.mark.parametrize("args, words", [(["--set", "terrain.angle_deg=5"], "terrain.angle_deg"),
                                         (["--profile", "warp"], "unknown profile 'warp'")])
def test_bench_rejects_bad_input_with_one_line(args, words):
    res = CliRunner().invoke(main, ["bench", "--seconds", "1", *args])
    assert res.exit_code == 2 and words in res.output
