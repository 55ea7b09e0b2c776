"""The reproduction's records turned into one JSON-ready dict: tables IV and V, incline limits, testbed."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from weaver_sandbox.core import paper
from weaver_sandbox.studies import batch as bx
from weaver_sandbox.studies import experiments as ex
from weaver_sandbox.studies.reproduce.claims import direction_checks
from weaver_sandbox.studies.reproduce.evidence import explanations
from weaver_sandbox.studies.reproduce.plan import IMPEDANCE, POSITION, SETS, TABLE_V_ANGLES, ReproduceConfig

#: Per-tick bool series "the body is over the terrain" (written by the runner's terrain-bounds check, if any).
ON_TERRAIN_KEY = "on_terrain"
#: The status of a run stopped because it left the terrain.
LEFT_TERRAIN = "left_terrain"
FLAT_METRICS = ("mean_power_w", "mean_velocity_mps", "cot", "mean_servo_power_w", "roll_var_rad2", "pitch_var_rad2")


def tagged(records: Sequence[bx.RunRecord], prefix: str) -> list[bx.RunRecord]:
    """The records whose tag is ``prefix`` or ``prefix:<something>``."""
    return [r for r in records if r.spec.tag == prefix or r.spec.tag.startswith(prefix + ":")]


def _angle(tag: str) -> float:
    return float(tag.split(":", 1)[1])


def effective_friction(record: bx.RunRecord) -> float:
    """Foot-ground Coulomb coefficient: PyBullet multiplies the terrain's and the foot's (URDF) values."""
    from weaver_sandbox.core.mass_model import MassModel

    return float(record.scenario.terrain.friction) * float(MassModel().foot_lateral_friction)


def _f(v) -> float | None:
    return None if v is None else float(v)


def _stats(records, key) -> dict:
    return bx.metric_stats(r.metrics.get(key) for r in records)


def analyse_flat(records) -> dict:
    flat = tagged(records, "flat")
    out = {}
    for label in (s.label for s in SETS):
        runs = [r for r in flat if r.label == label]
        out[label] = {"n_runs": len(runs), "statuses": [r.status for r in runs],
                      **{m: _stats(runs, m) for m in FLAT_METRICS}}
    return out


def _table_v_cell(runs) -> dict:
    judged = [ex.judge_walk(r) for r in runs]
    ok = [r for r, j in zip(runs, judged, strict=True) if j["success"]]
    return {"n_runs": len(runs), "n_success": len(ok), "statuses": [r.status for r in runs],
            "cot_success": _stats(ok, "cot"), "cot_all": _stats(runs, "cot"),
            "velocity": _stats(runs, "mean_velocity_mps"), "power": _stats(runs, "mean_power_w")}


def analyse_table_v(records) -> dict:
    walk = tagged(records, "walk")
    out: dict[str, Any] = {}  # angle -> controller set -> cell, and the 20 deg CoT reduction (%)
    for a in TABLE_V_ANGLES:
        out[f"{a:g}"] = {label: _table_v_cell([r for r in walk if r.label == label and _angle(r.spec.tag) == a])
                         for label in (s.label for s in SETS)}
    r20 = out.get("20", {})
    p, i = (r20.get(s.label, {}).get("cot_success", {}).get("mean") for s in SETS)
    out["cot_reduction_20deg_pct"] = None if p is None or i is None else 100.0 * (1.0 - i / p)
    return out


def analyse_limits(records) -> dict:
    subset = [r for r in records if r.spec.tag.split(":")[0] in ("walk", "static")]
    summary = ex.incline_summary(subset)
    edge: dict[str, list[dict]] = {}
    for r in tagged(records, "edge"):
        j = ex.judge_walk(r)
        edge.setdefault(r.label, []).append(j)
    summary["edge"] = edge
    friction = {effective_friction(r) for r in subset}
    summary["effective_friction"] = sorted(friction)
    return summary


def _segment_cot(record: bx.RunRecord, name: str) -> float | None:
    seg = record.segment_metrics.get(name) or {}
    if not seg.get("duration_s"):
        return None
    return _f(seg.get("cot"))


def on_terrain_series(record: bx.RunRecord) -> dict | None:
    """The run's series cut to the ticks over the terrain: all ticks if the record has no
    :data:`ON_TERRAIN_KEY` series and the run did not leave the terrain; ``None`` if it left the terrain
    and the record cannot say when (then none of its ticks count)."""
    s = record.series
    mask = s.get(ON_TERRAIN_KEY)
    if mask is None:
        return None if record.status == LEFT_TERRAIN else dict(s)
    keep = np.asarray(mask, dtype=bool)
    n = len(keep)
    return {k: (np.asarray(v)[keep] if len(np.shape(v)) and len(v) == n else v) for k, v in s.items()}


def _s_table(stabilised, reference, ranges: Mapping) -> dict:
    """S_roll / S_pitch per range of x, on-terrain ticks only ({} if a group has no runs left)."""
    from weaver_sandbox.core.metrics import variance_reduction_runs

    stab = [x for x in (on_terrain_series(r) for r in stabilised) if x is not None]
    ref = [x for x in (on_terrain_series(r) for r in reference) if x is not None]
    if not stab or not ref:
        return {}
    return {k: variance_reduction_runs(stab, ref, x_range=xr) for k, xr in ranges.items()}


def _run_row(r: bx.RunRecord, segments: Mapping) -> dict:
    """One testbed run as the report lists it."""
    return {"controller": r.label, "tag": r.spec.tag, "seed": r.seed, "status": r.status,
            "on_terrain": r.status != LEFT_TERRAIN,
            "start_x_m": float(r.scenario.start.x_m),
            "end_x_m": float(r.series["body_pos_m"][-1, 0]) if len(r.series.get("t_s", ())) else None,
            "cot": r.metrics.get("cot"), "duration_s": r.metrics.get("duration_s"),
            "torque_limit_hit_fraction": r.metrics.get("torque_limit_hit_fraction"),
            "segment_cot": {k: _segment_cot(r, k) for k in segments},
            "segment_torque_limit": {k: (r.segment_metrics.get(k) or {}).get("torque_limit_hit_fraction")
                                     for k in segments},
            "run_dir": r.run_dir}


def _cot_in_first_segment(out: dict, imp, pos, first: str | None) -> None:
    """CoT in segment A per controller and the reduction by impedance + inclination (into ``out``)."""
    cot_imp_a = bx.metric_stats(_segment_cot(r, first) for r in imp) if first else {}
    cot_pos_a = bx.metric_stats(_segment_cot(r, first) for r in pos if _segment_cot(r, first) is not None) \
        if first else {}
    out["cot_A"] = {IMPEDANCE.label: cot_imp_a, POSITION.label: cot_pos_a}
    if cot_imp_a.get("mean") is not None and cot_pos_a.get("mean") is not None:
        out["cot_reduction_A_pct"] = 100.0 * (1.0 - cot_imp_a["mean"] / cot_pos_a["mean"])
    elif cot_pos_a.get("n_inf"):
        out["cot_reduction_A_pct"] = 100.0  # position made no progress in A: its CoT is infinite
    else:
        out["cot_reduction_A_pct"] = None


def analyse_testbed(records) -> dict:
    tb = tagged(records, "testbed")
    imp = [r for r in tb if r.label == IMPEDANCE.label]
    pos = [r for r in tb if r.label == POSITION.label]
    out: dict = {"impedance_runs": len(imp), "position_runs": len(pos)}
    if not tb:
        return out
    segments = next((r.segments for r in tb if r.segments), {})
    ranges = {}
    if segments:
        names = list(segments)
        ranges = {names[0]: tuple(segments[names[0]]), "B-D": (segments[names[1]][0], segments[names[-1]][1])}
    out["segments"] = {k: list(v) for k, v in segments.items()}
    out["ranges"] = {k: list(v) for k, v in ranges.items()}
    # the paper compares runs on one physical testbed; here each seed draws its own stones, so the primary
    # S_i pairs the position runs with the impedance runs on the same seeds (same terrain), the second pools all
    pos_seeds = {r.seed for r in pos}
    paired = [r for r in imp if r.seed in pos_seeds]
    out["paired_impedance_runs"] = sum(on_terrain_series(r) is not None for r in paired)
    out["on_terrain_impedance_runs"] = sum(on_terrain_series(r) is not None for r in imp)
    out["variance_reduction_pct"] = _s_table(paired, pos, ranges)
    out["variance_reduction_all_pct"] = _s_table(imp, pos, ranges)
    out["runs"] = [_run_row(r, segments) for r in tb]
    imp_on, pos_on = ([r for r in g if r.status != LEFT_TERRAIN] for g in (imp, pos))
    _cot_in_first_segment(out, imp_on, pos_on, names[0] if segments else None)
    out["cot_whole"] = {IMPEDANCE.label: _stats(imp_on, "cot"),
                        POSITION.label: _stats([r for r in pos_on if r.spec.tag == "testbed"], "cot")}
    out["imp_goal_reached"] = sum(r.status == "goal_reached" for r in imp)
    return out


def paper_json() -> dict:
    """The paper's results (:mod:`weaver_sandbox.core.paper`) as the reproduction's JSON holds them."""
    return {"table_iv": paper.TABLE_IV, "table_v": {f"{k:g}": v for k, v in paper.TABLE_V.items()},
            "cot_reduction_20deg_pct": paper.COT_REDUCTION_20DEG_PCT, "limits_deg": paper.LIMITS_DEG,
            "testbed": paper.TESTBED}


def analyse(records: Sequence[bx.RunRecord], cfg: ReproduceConfig, wall_time_s: float | None = None) -> dict:
    """Everything the report shows, JSON-ready."""
    a: dict[str, Any] = {"config": cfg.as_dict(), "paper": paper_json(), "table_iv": analyse_flat(records),
         "table_v": analyse_table_v(records), "limits": analyse_limits(records), "testbed": analyse_testbed(records),
         "wall_time_s": wall_time_s, "n_runs": len(records),
         "run_wall_time_s": float(sum(r.wall_time_s for r in records))}
    a["checks"] = direction_checks(a)
    a["explanations"] = explanations(a, a["checks"])
    return a
