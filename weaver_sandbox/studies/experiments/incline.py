"""The incline-limit experiment (``weaver incline``): per controller set, the steepest slope it walks up
and the steepest it stands on. The walking and static criteria are the constants ``WALK_*`` and
``STATIC_*`` below (documented in ``weaver incline --help`` and the report)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from weaver_sandbox.studies.batch import ExperimentInputError, RunRecord, RunSpec, derive_seeds, run_overrides
from weaver_sandbox.studies.batch.tables import fmt_num
from weaver_sandbox.studies.experiments.sets import ControllerSet

if TYPE_CHECKING:
    from weaver_sandbox.sim.terrain.slope import SlopeTerrainConfig

#: Run statuses that end a run successfully or at least without failure.
OK_STATUSES = ("completed", "goal_reached")

#: Scenario of the walking test: a plane incline with the robot starting on it (see its file).
WALK_SCENARIO = "incline_walk"
#: Scenario of the static test: standing still on the incline, facing uphill.
STATIC_SCENARIO = "incline_static"
#: Walking up counts as a success if the goal is reached, or if the run completes (neither fell nor
#: stuck nor diverged) after the body centre climbed at least this far (m, horizontal, along the
#: ascent direction, on the incline part).
WALK_MIN_PROGRESS_M = 0.5
#: Standing is a success if the run neither falls nor diverges and no foot moves more than this (m,
#: horizontal, world frame) between the start of the run and its end: the feet are what slides down
#: an incline. The body origin is not used because the posture controllers move it on purpose (the
#: inclination controller pitches the body ~10 deg toward level, shifting its origin ~5 cm). The robot
#: is set down aligned with the incline and settles 0.5 s before t = 0 (``sim.world.SimRobot``), so
#: no landing slide is counted.
STATIC_MAX_SLIP_M = 0.02


def parse_angles(text: str | Sequence[float], what: str = "--angles") -> list[float]:
    """``"10,15,20"`` -> [10.0, 15.0, 20.0]; each in [0, 60] deg, no duplicates."""
    items = text.split(",") if isinstance(text, str) else list(text)
    out: list[float] = []
    for item in items:
        if isinstance(item, str) and not item.strip():
            continue
        try:
            a = float(item)
        except (TypeError, ValueError):
            raise ExperimentInputError(f"{what}: {item!r} is not a number of degrees") from None
        if not (math.isfinite(a) and 0.0 <= a <= 60.0):
            raise ExperimentInputError(f"{what}: {item!r} must be an angle in [0, 60] deg")
        if a in out:
            raise ExperimentInputError(f"{what}: {a:g} is listed twice")
        out.append(a)
    if not out:
        raise ExperimentInputError(f"{what}: no angle given")
    return sorted(out)


def plan_incline(sets: Sequence[ControllerSet], walk_angles: Sequence[float], static_angles: Sequence[float], *,
                 root_seed: int = 0, walk_scenario: str = WALK_SCENARIO, static_scenario: str = STATIC_SCENARIO,
                 walk_duration_s: float | None = None, static_duration_s: float | None = None,
                 extra: Sequence[str] = (), plots: bool = True) -> list[RunSpec]:
    """One walking run per set x angle and one standing run per set x static angle (seed: run 0 of
    ``root_seed``). Tags are ``walk:<angle>`` and ``static:<angle>``."""
    seed = derive_seeds(root_seed, 1)[0]
    specs = []
    for kind, scenario, angles, duration in (("walk", walk_scenario, walk_angles, walk_duration_s),
                                             ("static", static_scenario, static_angles, static_duration_s)):
        for cs in sets:
            for a in angles:
                ov = tuple(run_overrides(cs.leg, cs.inclination, seed, duration, [f"terrain.angle_deg={a:g}", *extra]))
                specs.append(RunSpec(scenario, ov, cs.label, 0, seed, f"{kind}:{a:g}",
                                     f"runs/{kind}/{cs.slug}/{a:g}deg", plots))
    return specs


def _ascent(record: RunRecord) -> tuple[np.ndarray, np.ndarray, SlopeTerrainConfig]:
    """Horizontal unit vector of the ascent and the start xy (world), and the slope terrain config."""
    from weaver_sandbox.sim.terrain.slope import SlopeTerrainConfig

    sc = record.scenario
    terrain = sc.terrain
    if not (terrain.type == "slope" and isinstance(terrain, SlopeTerrainConfig)):
        raise ExperimentInputError(f"the incline tests need a slope terrain, got {terrain.type!r}", file=sc.name,
                                   key="terrain.type")
    ang = sc.start.yaw_rad + terrain.heading_rad
    return np.array([math.cos(ang), math.sin(ang)]), np.array([sc.start.x_m, sc.start.y_m]), terrain


def climb_m(record: RunRecord) -> np.ndarray:
    """(N,) horizontal position of the body centre along the ascent, measured from the incline's foot line
    (negative: before it), m."""
    u, start, terrain = _ascent(record)
    xy = np.asarray(record.series["body_pos_m"], dtype=float)[:, :2]
    return (xy - start) @ u - terrain.run_up_m


def judge_walk(record: RunRecord) -> dict:
    """Did the run walk up the incline? Success if ``goal_reached``, or if it ``completed`` after climbing
    at least :data:`WALK_MIN_PROGRESS_M` on the incline part; a ``fell``/``stuck``/``diverged`` run fails."""
    _, _, terrain = _ascent(record)
    c = climb_m(record) if len(record.series.get("t_s", ())) else np.zeros(1)
    top = terrain.length_m * math.cos(terrain.angle_rad)
    on_incline = np.clip(c, 0.0, top)
    progress = float(on_incline.max() - on_incline[0]) if c.size else 0.0
    status = record.status
    if status == "goal_reached":
        ok, reason = True, "goal reached"
    elif status == "completed":
        ok = progress >= WALK_MIN_PROGRESS_M
        took = fmt_num(record.metrics.get("duration_s"), 3)
        reason = (f"climbed {progress:.2f} m >= {WALK_MIN_PROGRESS_M:g} m" if ok else
                  f"climbed only {progress:.2f} m < {WALK_MIN_PROGRESS_M:g} m in {took} s")
    else:
        ok, reason = False, status + (f" ({record.message})" if record.message else "")
    m = record.metrics
    return {"angle_deg": float(terrain.angle_deg), "success": bool(ok), "status": status, "reason": reason,
            "progress_m": progress, "cot": m.get("cot"), "mean_velocity_mps": m.get("mean_velocity_mps"),
            "foot_slip_m": m.get("foot_slip_m"), "torque_limit_hit_fraction": m.get("torque_limit_hit_fraction"),
            "run_dir": record.run_dir}


def judge_static(record: RunRecord) -> dict:
    """Did the robot stand on the incline? Success if the run neither fell nor diverged and no foot slid
    :data:`STATIC_MAX_SLIP_M` or more (horizontal displacement from the first to the last tick)."""
    u, _, terrain = _ascent(record)
    feet = np.asarray(record.series.get("foot_world_m", np.zeros((0, 6, 3))), dtype=float)
    pos = np.asarray(record.series.get("body_pos_m", np.zeros((0, 3))), dtype=float)
    t = np.asarray(record.series.get("t_s", np.zeros(0)), dtype=float)
    if len(t) >= 2:
        d = feet[-1, :, :2] - feet[0, :, :2]
        slip = float(np.linalg.norm(d, axis=1).max())
        down = float(-(d @ u).mean())
        body = float(np.linalg.norm(pos[-1] - pos[0]))
        span = float(t[-1] - t[0])
    else:
        slip = down = body = float("nan")
        span = 0.0
    rpy = np.asarray(record.series.get("body_rpy_rad", np.zeros((0, 3))), dtype=float)
    contact = np.asarray(record.series.get("contact", np.zeros((0, 6))), dtype=bool)
    liftoffs = int((contact[:-1] & ~contact[1:]).sum()) if len(contact) >= 2 else 0
    status = record.status
    if status not in OK_STATUSES:
        ok, reason = False, status + (f" ({record.message})" if record.message else "")
    elif not math.isfinite(slip):
        ok, reason = False, "run too short to judge"
    else:
        ok = slip < STATIC_MAX_SLIP_M
        reason = f"feet slid up to {100 * slip:.1f} cm in {span:.1f} s" + \
            (f" (< {100 * STATIC_MAX_SLIP_M:g} cm)" if ok else f" (>= {100 * STATIC_MAX_SLIP_M:g} cm)")
    return {"angle_deg": float(terrain.angle_deg), "success": bool(ok), "status": status, "reason": reason,
            "slip_m": _finite_or_none(slip), "slip_downhill_m": _finite_or_none(down),
            "body_displacement_m": _finite_or_none(body),
            "liftoffs_per_s": liftoffs / span if span > 0 else None,
            "mean_pitch_deg": float(np.degrees(rpy[:, 1].mean())) if len(rpy) else None,
            "mean_power_w": record.metrics.get("mean_power_w"),
            "torque_limit_hit_fraction": record.metrics.get("torque_limit_hit_fraction"),
            "run_dir": record.run_dir}


def _finite_or_none(v: float) -> float | None:
    return v if math.isfinite(v) else None


def limit_of(results: Sequence[Mapping]) -> dict:
    """Steepest success and the steepest angle up to which every tested angle succeeded (None if none)."""
    ordered = sorted(results, key=lambda r: r["angle_deg"])
    ok = [r["angle_deg"] for r in ordered if r["success"]]
    consecutive = None
    for r in ordered:
        if not r["success"]:
            break
        consecutive = r["angle_deg"]
    first_fail = next((r["angle_deg"] for r in ordered if not r["success"]), None)
    return {"steepest_success_deg": max(ok) if ok else None, "all_up_to_deg": consecutive,
            "first_failure_deg": first_fail}


def incline_criteria() -> dict:
    return {"walk": {"scenario": WALK_SCENARIO, "success": "goal_reached, or completed (not fell/stuck/diverged) "
                     f"after the body centre climbed >= {WALK_MIN_PROGRESS_M:g} m (horizontal) on the incline",
                     "min_progress_m": WALK_MIN_PROGRESS_M},
            "static": {"scenario": STATIC_SCENARIO, "success": "not fell/diverged and no foot slid "
                       f">= {100 * STATIC_MAX_SLIP_M:g} cm (horizontal, first to last tick)",
                       "max_slip_m": STATIC_MAX_SLIP_M}}


def incline_summary(records: Iterable[RunRecord]) -> dict:
    """``{"criteria", "controllers": {label: {"walk": {limit..., "angles": [...]}, "static": {...}}}}``
    from the records of :func:`plan_incline` (tags ``walk:``/``static:``)."""
    out: dict = {"criteria": incline_criteria(), "controllers": {}}
    for r in records:
        kind = r.spec.tag.split(":", 1)[0]
        if kind not in ("walk", "static"):
            continue
        judged = judge_walk(r) if kind == "walk" else judge_static(r)
        entry = out["controllers"].setdefault(r.label, {}).setdefault(kind, {"angles": []})
        entry["angles"].append(judged)
    for by_kind in out["controllers"].values():
        for kind, entry in by_kind.items():
            entry["angles"] = _per_angle(entry["angles"], kind)
            entry.update(limit_of(entry["angles"]))
    return out


def _per_angle(judged: Sequence[dict], kind: str) -> list[dict]:
    """One entry per angle: a single run as judged; several runs merged (success only if all succeeded,
    the smallest climb / largest slip, the runs listed under ``runs``)."""
    by_angle: dict[float, list[dict]] = {}
    for j in judged:
        by_angle.setdefault(j["angle_deg"], []).append(j)
    out = []
    for angle in sorted(by_angle):
        runs = by_angle[angle]
        if len(runs) == 1:
            out.append(runs[0] | {"n_runs": 1, "n_success": int(runs[0]["success"])})
            continue
        n_ok = sum(r["success"] for r in runs)
        worst = next((r for r in runs if not r["success"]), runs[0])
        merged = dict(worst) | {"success": n_ok == len(runs), "n_runs": len(runs), "n_success": n_ok,
                                "reason": f"{n_ok} of {len(runs)} runs succeeded; " + worst["reason"], "runs": runs}
        key, pick = ("progress_m", min) if kind == "walk" else ("slip_m", max)
        vals = [r[key] for r in runs if r.get(key) is not None]
        merged[key] = pick(vals) if vals else None
        out.append(merged)
    return out
