"""Real-time factors of bare stepping and of the full stack, per physics profile (``weaver bench``).

For each profile (a named set of scenario overrides, :data:`PROFILES`) and each of ``repeats`` rounds:
a **full** pass (:func:`weaver_sandbox.studies.runner.run_scenario` unchanged, timed through its
``on_tick`` callback) with a **bare** world (:class:`~weaver_sandbox.studies.bench_parts.BareWorld`, the
servo model and PyBullet only, replaying the full run's goals) stepped after each full tick, so both see
the same machine load; then a **parts** pass (:mod:`weaver_sandbox.studies.bench_parts`). Profiles are
interleaved within each round, so their ratios are measured side by side.

Each round gives one value per figure (real-time factor = simulated / wall time; overhead ratio = full /
bare CPU time of the calling thread); the result reports their median over the rounds with the spread
(min, max, quartiles), so a single noisy round can neither pass nor fail the goal.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping

import numpy as np

from weaver_sandbox.config.scenario import Scenario
from weaver_sandbox.core.errors import InputError
from weaver_sandbox.core.robot import WEAVER, WeaverParams
from weaver_sandbox.studies.bench_parts import BareWorld, cpu_clock, parts_ms, parts_pass
from weaver_sandbox.studies.runner import run_scenario

#: The issue's goal: the full stack costs at most this many times bare stepping (median of the rounds).
GOAL_RATIO = 1.25

#: Physics profiles ``weaver bench`` times by default: name -> scenario overrides (dotted key -> value).
#: A profile of the engine (``sim.profile``) is one more line, e.g. ``"fast": {"sim.profile": "fast"}``.
PROFILES: dict[str, dict[str, str]] = {
    "reference": {},
    "fast": {"sim.profile": "fast"},
}

#: Wall clock, for the real-time factors.
_wall = time.perf_counter

RESULT_KEYS = ("scenario", "controller", "terrain", "sim_time_s", "ticks", "control_dt_s", "repeats", "clock",
               "statistic", "goal_ratio", "profiles", "full_rtf_ratio_to_first")
PROFILE_KEYS = ("overrides", "status", "physics_steps_per_tick", "bare", "full", "overhead_ratio",
                "overhead_ratio_wall", "meets_goal", "meets_goal_every_round", "parts_ms_per_tick",
                "parts_ratio_to_bare", "replay_identical")


def overrides_for(profile: str) -> list[str]:
    """The ``KEY=VALUE`` scenario overrides of a profile of :data:`PROFILES` (InputError naming the choices)."""
    if profile not in PROFILES:
        raise InputError(f"unknown profile {profile!r}; choose from {', '.join(PROFILES)}", key="--profile")
    return [f"{k}={v}" for k, v in PROFILES[profile].items()]


def spread(values) -> dict:
    """Median, min, max and quartiles (numpy's linear interpolation) of the rounds' values, and the values."""
    v = np.asarray(values, dtype=float)
    q1, med, q3 = (float(x) for x in np.percentile(v, [25, 50, 75]))
    return {"median": med, "min": float(v.min()), "max": float(v.max()), "q1": q1, "q3": q3,
            "values": v.tolist()}


def _full_pass(scenario: Scenario, params: WeaverParams, goals: np.ndarray | None = None) -> dict:
    """``run_scenario`` as it is; with ``goals`` (a previous run's q_goal_rad) a bare world is stepped
    after each full tick. Per tick (from tick 2 on) the CPU and wall time of the full and of the bare tick."""
    bare = BareWorld(scenario, goals, params) if goals is not None else None
    rows: list[tuple[float, float, float, float]] = []
    last = [0.0, 0.0]

    def on_tick(i: int, n: int) -> None:
        c, w = cpu_clock(), _wall()
        full = (c - last[0], w - last[1])
        bare_cost = (0.0, 0.0)
        if bare is not None:
            bare.tick(i - 1)
            c2, w2 = cpu_clock(), _wall()
            bare_cost = (c2 - c, w2 - w)
            c, w = c2, w2
        if i > 1:  # tick 1 starts inside run_scenario's set-up
            rows.append(full + bare_cost)
        last[0], last[1] = c, w

    try:
        result = run_scenario(scenario, params=params, on_tick=on_tick)
        tail = (cpu_clock() - last[0], _wall() - last[1])
        identical = (bare is not None and goals is not None and len(rows) + 1 == len(goals)
                     and bool(np.array_equal(bare.last_torque_nm(), result.series["torque_true_nm"][-1].ravel())))
    finally:
        if bare is not None:
            bare.close()
    n = len(rows) + 1
    if n < 3:
        raise InputError(f"the run ended after {n} ticks ({result.status}); benchmark a longer run", file=scenario.name)
    a = np.array(rows)
    return {"result": result, "ticks": n, "full_cpu": a[:, 0], "full_wall": a[:, 1], "bare_cpu": a[:, 2],
            "bare_wall": a[:, 3], "tail_cpu": tail[0], "tail_wall": tail[1], "replay_identical": identical}


def _round_figures(f: dict, dt: float) -> dict[str, float]:
    """One round's figures: seconds per tick (CPU, wall; the full stack's include its tail after the last
    tick), real-time factors and overhead ratios."""
    n = f["ticks"]
    bare_cpu, bare_wall = float(f["bare_cpu"].mean()), float(f["bare_wall"].mean())
    full_cpu = float(f["full_cpu"].mean()) + f["tail_cpu"] / n
    full_wall = float(f["full_wall"].mean()) + f["tail_wall"] / n
    return {"bare_cpu": bare_cpu, "bare_wall": bare_wall, "full_cpu": full_cpu, "full_wall": full_wall,
            "bare_rtf": dt / bare_wall, "full_rtf": dt / full_wall, "ratio": full_cpu / bare_cpu,
            "bare_rtf_cpu": dt / bare_cpu, "full_rtf_cpu": dt / full_cpu,
            "ratio_wall": full_wall / bare_wall, "tail_ms": f["tail_cpu"] * 1e3}


def _profile_result(overrides: list[str], scenario: Scenario, rounds: list[dict], parts: list[dict],
                    n: int, status: str) -> dict:
    """The JSON-ready result of one profile from its rounds' figures (keys :data:`PROFILE_KEYS`)."""
    col = {k: [r[k] for r in rounds] for k in rounds[0] if k != "identical"}
    ms = parts_ms(parts, n)
    bare_ms = spread(np.array(col["bare_cpu"]) * 1e3)
    ratio = spread(col["ratio"])
    return {
        "overrides": overrides, "status": status, "physics_steps_per_tick": scenario.sim.substeps,
        "bare": {"ms_per_tick": bare_ms, "wall_ms_per_tick": spread(np.array(col["bare_wall"]) * 1e3),
                 "rtf": spread(col["bare_rtf"]), "rtf_cpu": spread(col["bare_rtf_cpu"])},
        "full": {"ms_per_tick": spread(np.array(col["full_cpu"]) * 1e3),
                 "wall_ms_per_tick": spread(np.array(col["full_wall"]) * 1e3), "rtf": spread(col["full_rtf"]),
                 "rtf_cpu": spread(col["full_rtf_cpu"]), "tail_ms": spread(col["tail_ms"])},
        "overhead_ratio": ratio, "overhead_ratio_wall": spread(col["ratio_wall"]),
        "meets_goal": ratio["median"] <= GOAL_RATIO, "meets_goal_every_round": ratio["max"] <= GOAL_RATIO,
        "parts_ms_per_tick": ms, "parts_ratio_to_bare": {k: v / bare_ms["median"] for k, v in ms.items()},
        "replay_identical": all(r["identical"] for r in rounds),
    }


def bench(scenarios: Scenario | Mapping[str, Scenario], *, repeats: int = 5, params: WeaverParams = WEAVER,
          overrides: Mapping[str, list[str]] | None = None, progress: Callable[[str], None] | None = None) -> dict:
    """Benchmark one scenario per profile (``{name: scenario}``, or one scenario as ``{"reference": it}``); the
    scenarios' ``duration_s`` is the simulated time per pass. ``overrides`` (name -> ``KEY=VALUE`` list) is
    only recorded. A JSON-ready dict, keys :data:`RESULT_KEYS`; ``profiles`` maps each name to
    :data:`PROFILE_KEYS`, where every figure is :func:`spread` over ``repeats`` rounds (``median`` ...).
    ``full_rtf_ratio_to_first``: per profile, the spread of its full-stack real-time factor over the first
    profile's, paired round by round.
    """
    if repeats < 1:
        raise InputError(f"must be >= 1, got {repeats}", key="--repeats")
    scenarios = {"reference": scenarios} if isinstance(scenarios, Scenario) else dict(scenarios)
    say = progress or (lambda text: None)
    first: dict[str, dict] = {}
    goals: dict[str, np.ndarray] = {}
    rounds: dict[str, list[dict]] = {k: [] for k in scenarios}
    parts: dict[str, list[dict]] = {k: [] for k in scenarios}
    for name, sc in scenarios.items():
        say(f"{name}: warm-up, full stack")
        first[name] = _full_pass(sc, params)
        goals[name] = first[name]["result"].series["q_goal_rad"]
    for r in range(repeats):
        for name, sc in scenarios.items():  # profiles side by side in every round
            say(f"{name}: round {r + 1}/{repeats}: full stack and bare stepping, then parts")
            f = _full_pass(sc, params, goals[name])
            dt = float(f["result"].series["t_s"][1] - f["result"].series["t_s"][0])
            rounds[name].append(_round_figures(f, dt) | {"identical": f["replay_identical"]})
            parts[name].append(parts_pass(sc, goals[name], params))
    ref_name, ref = next(iter(scenarios.items()))
    ref_series = first[ref_name]["result"].series
    dt, n = float(ref_series["t_s"][1] - ref_series["t_s"][0]), first[ref_name]["ticks"]
    return {
        "scenario": ref.name,
        "controller": f"{ref.controller.leg}{' + inclination' if ref.controller.inclination else ''}",
        "terrain": ref.terrain.type, "sim_time_s": n * dt, "ticks": n, "control_dt_s": dt, "repeats": repeats,
        "clock": "thread CPU time (ms_per_tick, rtf_cpu, overhead_ratio); wall time (rtf, overhead_ratio_wall)",
        "statistic": "median over rounds; spread min/max and quartiles q1/q3", "goal_ratio": GOAL_RATIO,
        "profiles": {name: _profile_result(list((overrides or {}).get(name, [])), sc, rounds[name], parts[name],
                                           first[name]["ticks"], first[name]["result"].status)
                     for name, sc in scenarios.items()},
        "full_rtf_ratio_to_first": {name: spread([a["full_rtf"] / b["full_rtf"]
                                                  for a, b in zip(rounds[name], rounds[ref_name], strict=True)])
                                    for name in scenarios},
    }
