"""The fast profile beside the reference in one batch: the quick reproduction planned twice (``sim.profile``
reference and fast, same seeds), run interleaved on one pool so both see the same machine load, then
compared: every claim's verdict and incline verdict, CoT and velocity on flat ground, the table V
slopes and the testbed (per run pair, same seed), and the summed run wall time of each profile.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import replace

from weaver_sandbox.studies import batch as bx
from weaver_sandbox.studies.batch.stats import to_float
from weaver_sandbox.studies.converge.analysis import TOLERANCE

PROFILES = ("reference", "fast")
#: Run tags whose CoT and velocity are compared, and how the table names them.
GROUPS = {"flat": "flat", "walk:10": "slope 10 deg", "walk:20": "slope 20 deg", "walk:30": "slope 30 deg",
          "testbed": "testbed"}
METRICS = ("cot", "mean_velocity_mps")


def plan_validation(root_seed: int = 0, max_duration_s: float | None = None) -> list[bx.RunSpec]:
    """The quick reproduction's runs for each profile, interleaved (reference run k, fast run k, ...)."""
    from weaver_sandbox.studies.reproduce.plan import ReproduceConfig, plan_reproduction

    base = replace(ReproduceConfig.quick(root_seed=root_seed), max_duration_s=max_duration_s)
    plans = [plan_reproduction(replace(base, profile=p)) for p in PROFILES]
    return [replace(s, out_dir=None, plots=False) for pair in zip(*plans, strict=True) for s in pair]


def profile_of(record: bx.RunRecord) -> str:
    return record.scenario.sim.profile or "reference"


def _rel(ref: float | None, fast: float | None) -> float | None:
    if ref is None or fast is None or not (math.isfinite(ref) and math.isfinite(fast)) or ref == 0:
        return None
    return (fast - ref) / abs(ref)


def _mean(values) -> float | None:
    vals = [v for v in (to_float(x) for x in values) if v is not None and math.isfinite(v)]
    return sum(vals) / len(vals) if vals else None


def deltas(by_profile: Mapping[str, Sequence[bx.RunRecord]]) -> list[dict]:
    """Mean CoT and velocity per group and controller, reference vs fast (the same runs and seeds)."""
    out = []
    for tag, name in GROUPS.items():
        for label in sorted({r.label for r in by_profile["reference"] if r.spec.tag == tag}):
            for m in METRICS:
                ref, fast = (_mean(r.metrics.get(m) for r in by_profile[p] if r.spec.tag == tag and r.label == label)
                             for p in PROFILES)
                rel = _rel(ref, fast)
                out.append({"what": f"{name}, {label}, {m}", "reference": ref, "fast": fast, "rel": rel,
                            "within": rel is not None and abs(rel) <= TOLERANCE})
    return out


def incline_verdicts(analysis: Mapping) -> dict[str, bool]:
    """(controller, walk/static, angle) -> success of one reproduction's incline runs."""
    out = {}
    for label, c in analysis["limits"]["controllers"].items():
        for kind in ("walk", "static"):
            for a in c[kind]["angles"]:
                out[f"{label} {kind} {a['angle_deg']:g}"] = bool(a["success"])
    return out


def compare(records: Sequence[bx.RunRecord]) -> dict:
    """Both reproductions analysed and set side by side (JSON-ready)."""
    from weaver_sandbox.studies.reproduce.analysis import analyse
    from weaver_sandbox.studies.reproduce.plan import ReproduceConfig

    by_profile = {p: [r for r in records if profile_of(r) == p] for p in PROFILES}
    analyses = {p: analyse(by_profile[p], replace(ReproduceConfig.quick(), profile=p)) for p in PROFILES}
    checks = {p: {c["id"]: c["verdict"] for c in analyses[p]["checks"]} for p in PROFILES}
    inclines = {p: incline_verdicts(analyses[p]) for p in PROFILES}
    changed = sorted(k for k in checks["reference"] if checks["reference"][k] != checks["fast"].get(k))
    changed += sorted(k for k in inclines["reference"] if inclines["reference"][k] != inclines["fast"].get(k))
    wall = {p: float(sum(r.wall_time_s for r in by_profile[p])) for p in PROFILES}
    d = deltas(by_profile)
    return {"what": f"quick reproduction x 2 profiles, {len(records)} runs interleaved on one pool",
            "verdicts": "unchanged" if not changed else "changed: " + ", ".join(changed),
            "changed": changed, "checks": checks, "incline_verdicts": inclines, "deltas": d,
            "all_within_tolerance": all(x["within"] for x in d),
            "wall_reference_s": wall["reference"], "wall_fast_s": wall["fast"],
            "wall_ratio": wall["reference"] / wall["fast"] if wall["fast"] > 0 else None,
            "statuses": {p: [f"{r.spec.tag} {r.label} {r.status}" for r in by_profile[p]] for p in PROFILES}}
