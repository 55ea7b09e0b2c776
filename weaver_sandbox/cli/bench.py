"""``weaver bench``: real-time factors of bare stepping and of the full control stack per physics profile,
median of repeated rounds with the spread."""

from __future__ import annotations

import json

import click

from weaver_sandbox.cli.common import load_scenario_or_exit


@click.command()
@click.option("--scenario", "scenario_name", default="flat", show_default=True,
              help="Scenario to benchmark (a built-in name or a YAML file).")
@click.option("--seconds", type=click.FloatRange(min=0.5, max=600), default=10.0, show_default=True,
              help="Simulated time per pass.")
@click.option("--repeats", type=click.IntRange(min=1, max=20), default=5, show_default=True,
              help="Rounds; every figure is the median over them, with its spread.")
@click.option("--profile", "profiles", multiple=True, metavar="NAME",
              help="Physics profile to time (repeatable; default: all of weaver_sandbox.studies.bench.PROFILES).")
@click.option("--set", "sets", multiple=True, metavar="KEY=VALUE",
              help="Override a scenario key in every profile (repeatable).")
@click.option("--json", "as_json", is_flag=True, help="Print the result as JSON (keys: weaver_sandbox.studies.bench).")
def bench(scenario_name, seconds, repeats, profiles, sets, as_json):
    """Time (a) bare stepping -- servo model, torque control, stepSimulation and the feet's friction update
    -- and (b) the full stack (sensors, gait, controllers, IK, recording, metrics) on the same world and
    robot, for each physics profile; print both real-time factors, the overhead ratio (b)/(a) and the cost
    of each part per tick."""
    from weaver_sandbox.studies import bench as bm

    names = list(profiles) or list(bm.PROFILES)
    overrides = {name: bm.overrides_for(name) for name in names}
    scenarios = {name: load_scenario_or_exit(scenario_name, [*sets, *overrides[name], f"duration_s={seconds}"])
                 for name in names}
    say = (lambda text: None) if as_json else (lambda text: click.echo(f"  {text}", err=True))
    result = bm.bench(scenarios, repeats=repeats, overrides=overrides, progress=say)
    if as_json:
        click.echo(json.dumps(result, indent=2))
        return
    _print(result)


def _fmt(s: dict, digits: int = 2) -> str:
    """median [min-max] IQR q1-q3 of a :func:`weaver_sandbox.studies.bench.spread`."""
    f = f"{{:.{digits}f}}"
    return (f"{f.format(s['median'])} [{f.format(s['min'])}-{f.format(s['max'])}] "
            f"IQR {f.format(s['q1'])}-{f.format(s['q3'])}")


def _print(r: dict) -> None:
    from weaver_sandbox.studies.bench_parts import PART_HELP

    click.echo(f"{r['scenario']} ({r['controller']} on {r['terrain']}): {r['sim_time_s']:.1f} s simulated, "
               f"{r['ticks']} ticks; median [min-max] IQR q1-q3 of {r['repeats']} rounds")
    for name, p in r["profiles"].items():
        click.echo(f"profile {name} ({', '.join(p['overrides']) or 'no overrides'}): "
                   f"{p['physics_steps_per_tick']} physics steps per tick")
        click.echo(f"  bare stepping   {p['bare']['ms_per_tick']['median']:7.3f} ms/tick CPU   "
                   f"real-time factor {_fmt(p['bare']['rtf'])} (CPU time: {_fmt(p['bare']['rtf_cpu'])})")
        click.echo(f"  full stack      {p['full']['ms_per_tick']['median']:7.3f} ms/tick CPU   "
                   f"real-time factor {_fmt(p['full']['rtf'])} (CPU time: {_fmt(p['full']['rtf_cpu'])})")
        verdict = "meets" if p["meets_goal"] else "MISSES"
        every = "in every round" if p["meets_goal_every_round"] else "not in every round"
        click.echo(f"  overhead ratio  {_fmt(p['overhead_ratio'], 3)} (CPU time); "
                   f"wall {p['overhead_ratio_wall']['median']:.3f}; median {verdict} the goal <= {r['goal_ratio']} "
                   f"({every})")
        if name != next(iter(r["profiles"])):
            click.echo(f"  full-stack real-time factor / first profile's: {_fmt(r['full_rtf_ratio_to_first'][name])}")
        click.echo(f"  bare replay reproduces the full run bit for bit: {'yes' if p['replay_identical'] else 'NO'}")
        click.echo("  cost per control tick (CPU, fastest round per tick):")
        for part, ms in p["parts_ms_per_tick"].items():
            share = p["parts_ratio_to_bare"][part]
            click.echo(f"    {part:17s}{ms:8.3f} ms  {100 * share:6.1f} % of bare   {PART_HELP[part]}")
