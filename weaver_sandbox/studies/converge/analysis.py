"""The convergence study's records turned into one JSON-ready dict: per setting and case each metric,
its difference to the reference run on the same seed (relative, fraction), the reference's run-to-run
spread over its repetitions, the incline verdicts and the wall time; and the choice of ``fast``.

A metric *holds* at a setting when ``|rel| <= TOLERANCE`` or ``|value - ref| <= spread`` (the sample
std of the reference repetitions: a change smaller than the run-to-run spread is not a difference).
A setting *holds* when every metric holds, every verdict equals the reference's and every run ended
with the reference run's status.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from weaver_sandbox.sim.engine import REFERENCE_PHYSICS_RATE_HZ
from weaver_sandbox.studies import batch as bx
from weaver_sandbox.studies import experiments as ex
from weaver_sandbox.studies.batch.stats import to_float
from weaver_sandbox.studies.converge.grid import REFERENCE, Case, Setting, spec_tag

#: Relative band within which a metric counts as unchanged (the issue's 3 %).
TOLERANCE = 0.03
METRICS = {"flat": ("cot", "mean_velocity_mps", "foot_slip_m"),
           "testbed": ("cot", "mean_velocity_mps", "foot_slip_m", "progress_m")}
#: The testbed's S_i (eq. 23, %) in segment A: position and impedance + inclination on one seed.
S_METRICS = ("s_roll_A_pct", "s_pitch_A_pct")
S_CASE = "testbed_S"
#: S_i are compared in points of their 100 % scale (their reference value can be near 0).
S_SCALE_PCT = 100.0
#: A setting must be at least this much faster (summed run wall time) to be a ``fast`` candidate.
MIN_SPEEDUP = 1.2


def _num(v) -> float | None:
    f = to_float(v)
    return f if f is not None and math.isfinite(f) else None


def case_values(record: bx.RunRecord, case: Case) -> dict:
    """The metrics (flat/testbed) or the verdict with its margin (walk/static) of one run."""
    if case.kind == "walk":
        j = ex.judge_walk(record)
        return {"success": j["success"], "progress_m": j["progress_m"], "status": record.status}
    if case.kind == "static":
        j = ex.judge_static(record)
        return {"success": j["success"], "slip_m": j["slip_m"], "status": record.status}
    out = {m: _num(record.metrics.get(m)) for m in METRICS[case.kind] if m != "progress_m"}
    if case.kind == "testbed":
        x = record.series["body_pos_m"][:, 0]
        out["progress_m"] = float(x[-1] - record.scenario.start.x_m) if len(x) else None
    return out | {"status": record.status}


def s_values(pos: bx.RunRecord, imp: bx.RunRecord) -> dict:
    """S_roll / S_pitch in testbed segment A from one position and one impedance run (same seed)."""
    from weaver_sandbox.core.metrics import variance_reduction_runs
    from weaver_sandbox.studies.reproduce.analysis import on_terrain_series

    segments = imp.segments or pos.segments
    a = segments.get("A") if segments else None
    stab, ref = on_terrain_series(imp), on_terrain_series(pos)
    if a is None or stab is None or ref is None:
        return {m: None for m in S_METRICS}
    s = variance_reduction_runs([stab], [ref], x_range=tuple(a))
    return {"s_roll_A_pct": _num(s["s_roll_pct"]), "s_pitch_A_pct": _num(s["s_pitch_pct"])}


def _by_tag(records: Sequence[bx.RunRecord]) -> dict[str, dict[int, bx.RunRecord]]:
    out: dict[str, dict[int, bx.RunRecord]] = {}
    for r in records:
        out.setdefault(r.spec.tag, {})[r.spec.run_index] = r
    return out


def setting_values(records, setting: Setting, study_cases: Sequence[Case]) -> list[dict]:
    """Per repetition of ``setting``: case name -> values (incl. the testbed's S_i as :data:`S_CASE`)."""
    tags = _by_tag(records)
    reps = sorted({k for c in study_cases for k in tags.get(spec_tag(setting, c), {})})
    out = []
    for k in reps:
        row = {c.name: case_values(tags[spec_tag(setting, c)][k], c) for c in study_cases
               if k in tags.get(spec_tag(setting, c), {})}
        tb = [tags.get(spec_tag(setting, c), {}).get(k) for c in study_cases if c.kind == "testbed"]
        pos, imp = tb if len(tb) == 2 else (None, None)
        if pos is not None and imp is not None:
            row[S_CASE] = s_values(pos, imp)
        out.append(row)
    return out


def _metric_names(values: Mapping) -> list[str]:
    return [m for m in values if m != "status"]


def spreads(ref_reps: Sequence[Mapping]) -> dict[str, dict[str, dict]]:
    """Mean and sample std of every metric (not the verdicts) over the reference repetitions."""
    return {case_name: {m: bx.metric_stats(r.get(case_name, {}).get(m) for r in ref_reps)
                        for m in _metric_names(values)}
            for case_name, values in ref_reps[0].items() if "success" not in values}


def compare_metric(value, ref, spread: Mapping, scale: float | None = None) -> dict:
    """One metric against the reference run on the same seed; ``rel`` is the difference over ``scale``
    (default ``|ref|``; the S_i, percentages that can be near 0, use 100 %: a difference in points)."""
    v, r = _num(value), _num(ref)
    if v is None or r is None:
        return {"value": v, "ref": r, "rel": None, "holds": v is None and r is None}
    denom = scale if scale is not None else abs(r)
    rel = (v - r) / denom if denom != 0 else (0.0 if v == r else math.inf)
    std = spread.get("std") or 0.0
    mean = spread.get("mean")
    spread_rel = std / scale if scale is not None else (std / abs(mean) if mean else None)
    holds = abs(rel) <= TOLERANCE or abs(v - r) <= std
    return {"value": v, "ref": r, "rel": rel, "spread_rel": spread_rel, "holds": bool(holds)}


def compare_setting(values: Mapping, ref: Mapping, spread: Mapping) -> dict:
    """Every metric, verdict and status of one setting (its seed-0 run) against the reference's."""
    metrics, verdicts, statuses = {}, {}, {}
    for case_name, ref_vals in ref.items():
        vals = values.get(case_name, {})
        if "success" in ref_vals:
            verdicts[case_name] = {"value": vals.get("success"), "ref": ref_vals["success"],
                                   "margin": vals.get("progress_m", vals.get("slip_m")),
                                   "ref_margin": ref_vals.get("progress_m", ref_vals.get("slip_m")),
                                   "holds": vals.get("success") == ref_vals["success"]}
        else:
            metrics[case_name] = {m: compare_metric(vals.get(m), ref_vals.get(m), spread.get(case_name, {}).get(m, {}),
                                                    S_SCALE_PCT if m in S_METRICS else None)
                                  for m in _metric_names(ref_vals)}
        if "status" in ref_vals:
            statuses[case_name] = {"value": vals.get("status"), "ref": ref_vals["status"],
                                   "holds": vals.get("status") == ref_vals["status"]}
    holds = all(c["holds"] for m in metrics.values() for c in m.values()) and \
        all(v["holds"] for v in verdicts.values()) and all(s["holds"] for s in statuses.values())
    return {"metrics": metrics, "verdicts": verdicts, "statuses": statuses, "holds": bool(holds)}


def worst_rel(comparison: Mapping) -> float | None:
    """Largest |relative difference| over a setting's metrics."""
    rels = [abs(c["rel"]) for m in comparison["metrics"].values() for c in m.values() if c["rel"] is not None]
    return max(rels) if rels else None


def wall_s(records, setting: Setting, study_cases: Sequence[Case]) -> float:
    """Summed run wall time of the setting's repetition 0 (s)."""
    tags = _by_tag(records)
    return float(sum(tags[spec_tag(setting, c)][0].wall_time_s for c in study_cases
                     if 0 in tags.get(spec_tag(setting, c), {})))


def _cost(s: Mapping) -> tuple[float, float]:
    keys = s["keys"]
    return keys.get("physics_rate_hz", REFERENCE_PHYSICS_RATE_HZ), keys.get("solver_iterations", 50)


def choose_fast(rows: Sequence[Mapping]) -> dict | None:
    """The coarsest setting that holds (lowest physics rate, then fewest iterations, then the largest
    measured speed-up) among those that change only rate and iterations and are measurably faster
    (speed-up >= :data:`MIN_SPEEDUP`); None if none does."""
    ok = [r for r in rows if r["axis"] in ("physics_rate_hz", "solver_iterations", "combined") and r["holds"]
          and (r["speedup"] or 0.0) >= MIN_SPEEDUP]
    if not ok:
        return None
    best = min(ok, key=lambda r: (*_cost(r), -(r["speedup"] or 0.0)))
    return {"setting": best["name"], "keys": best["keys"], "speedup": best["speedup"], "worst_rel": best["worst_rel"]}


def analyse(records: Sequence[bx.RunRecord], grid: Sequence[Setting], study_cases: Sequence[Case],
            config: Mapping) -> dict:
    """Everything the study reports, JSON-ready (see the module docstring)."""
    ref_setting = next(s for s in grid if s.axis == REFERENCE)
    ref_reps = setting_values(records, ref_setting, study_cases)
    spread = spreads(ref_reps)
    ref_wall = wall_s(records, ref_setting, study_cases)
    rows = []
    for s in grid:
        values = setting_values(records, s, study_cases)[0]
        cmp_ = compare_setting(values, ref_reps[0], spread)
        w = wall_s(records, s, study_cases)
        rows.append({"name": s.name, "axis": s.axis, "value": s.value, "keys": dict(s.keys), "wall_s": w,
                     "speedup": ref_wall / w if w > 0 else None, "worst_rel": worst_rel(cmp_), **cmp_})
    return {"config": dict(config), "tolerance": TOLERANCE, "cases": [_case_json(c) for c in study_cases],
            "reference_reps": ref_reps, "spread": spread, "settings": rows, "fast": choose_fast(rows),
            "n_runs": len(records)}


def _case_json(c: Case) -> dict:
    return {"name": c.name, "kind": c.kind, "scenario": c.scenario, "controller": c.controller.label,
            "duration_s": c.duration_s, "overrides": list(c.extra)}


def json_ready(value):
    """``value`` with numpy scalars as Python numbers and non-finite floats as strings (strict JSON)."""
    if isinstance(value, Mapping):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    if isinstance(value, (np.floating, float)):
        f = float(value)
        return f if math.isfinite(f) else str(f)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def rejudge(a: Mapping) -> dict:
    """A stored study (``converge.json``) judged again from its stored values, references and spreads
    with this module's rules (after a rule changes, without running anything again)."""
    out = dict(a)
    rows = []
    for row in a["settings"]:
        metrics = {case: {m: compare_metric(c["value"], c["ref"], a["spread"].get(case, {}).get(m, {}),
                                            S_SCALE_PCT if m in S_METRICS else None) for m, c in ms.items()}
                   for case, ms in row["metrics"].items()}
        holds = all(c["holds"] for ms in metrics.values() for c in ms.values()) and \
            all(v["holds"] for v in row["verdicts"].values()) and all(s["holds"] for s in row["statuses"].values())
        new = {**row, "metrics": metrics, "holds": bool(holds)}
        new["worst_rel"] = worst_rel(new)
        rows.append(new)
    out["settings"] = rows
    out["fast"] = choose_fast(rows)
    return json_ready(out)
