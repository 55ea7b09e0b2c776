"""``weaver analyze``: linear analyses that choose parameters before any robot moves.

``weaver analyze impedance`` analyses the virtual impedance of eq. (20) (see
:mod:`weaver_sandbox.core.analysis.summary`) and writes into ``--out``: ``bode.png``, ``step.png``,
``pzmap.png``, ``delay.png``, ``sensing.png``, ``impedance.json`` and, with ``--grid``, ``grid.csv``, ``grid.md`` and
``grid.png``. Every file is written atomically. The parameters --stiffness, --omega0, --mass and
--damping are those of eq. (20) on its virtual clock; --time-scale X maps them to real time
(natural frequency X omega0), see :mod:`weaver_sandbox.core.impedance_model`; its default is the
impedance controller's. The contact loop includes the force-sensing chain
(:mod:`weaver_sandbox.core.analysis.sensing`: --read-delay-ticks, --friction-scale, --p-gain,
--ground-stiffness) and the report names the time scale that chain allows.

With ``--controller NAME`` (a leg plug-in, e.g. ``adaptive_impedance``; ``--param KEY=VALUE`` sets its
parameters) the impedance comes from the plug-in: every stiffness its schedule can reach is analysed
(:mod:`weaver_sandbox.core.analysis.schedule`; ``schedule.csv``, ``schedule.png``, the table on stdout) and
the full report is that of the least-margin one. A schedule that leaves the stable region (gain margin
below the minimum of 2 at any reachable stiffness) is refused with one line, exit 2.

``weaver analyze bridge`` checks the analysis against the simulator (:mod:`weaver_sandbox.studies.bridge`):
the standing robot of ``scenarios/impedance_bench.yaml`` gets a payload load step and ``--out``
receives ``bridge.png`` (simulated deflection over the analytic prediction), ``bridge.json`` (the
figures sim vs analytic vs lumped model and the causes in numbers) and ``bridge_series.csv``.
"""

from __future__ import annotations

import io
import math

import click

from weaver_sandbox.cli import analyze_model as model
from weaver_sandbox.cli.common import UserInputError
from weaver_sandbox.cli.options import check_number, check_range, out_folder_option
from weaver_sandbox.core import paper


@click.group()
def analyze() -> None:
    """Linear analyses (python-control) of the controllers' parameters."""


def _png_bytes(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    return buf.getvalue()


def _save_fig(fig, path) -> None:
    from weaver_sandbox.io.results import atomic_write_bytes

    atomic_write_bytes(path, _png_bytes(fig))


def write_grid(out, imp, report: dict) -> None:
    """grid.csv, grid.md and grid.png over the default omega0 x D grid at the command's stiffness."""
    from weaver_sandbox.core.analysis import summary
    from weaver_sandbox.io.results import atomic_write_text
    from weaver_sandbox.viz.analysis import grid_figure

    stance = report["gait"]["stance_s"]
    rate = report["discrete"]["rate_hz"]
    rows = summary.impedance_grid(imp.c_n_per_m, report["load_n"], stance, rate)
    atomic_write_text(out / "grid.csv", summary.grid_csv(rows))
    atomic_write_text(out / "grid.md", summary.grid_markdown(rows, rate))
    _save_fig(grid_figure(rows, summary.GRID_OMEGA0_RAD_S, summary.GRID_DAMPING, imp, rate), out / "grid.png")


def analyse_schedule(models, rate, chain, stage):
    """Analyse every reachable impedance, refuse an unstable schedule, write schedule.csv/png into ``stage``;
    returns (the least-margin model, the text lines)."""
    from weaver_sandbox.core.analysis import schedule
    from weaver_sandbox.io.results import atomic_write_text
    from weaver_sandbox.viz.analysis import schedule_figure

    points = schedule.schedule_points(models, rate, chain)
    schedule.check_schedule(points)
    atomic_write_text(stage / "schedule.csv", schedule.schedule_csv(points))
    _save_fig(schedule_figure(points, models), stage / "schedule.png")
    worst = min(range(len(points)), key=lambda i: points[i].gain_margin)
    return models[worst], schedule.schedule_lines(points)


@analyze.command("impedance")
@click.option("--stiffness", type=float, default=None, help="Virtual stiffness c in N/m, 1..1e6 [paper: 1044].")
@click.option("--omega0", type=float, default=None, help="Natural frequency of eq. 20 in 1/s, 0.01..100 [paper: 0.89].")
@click.option("--damping", type=float, default=None, help="Damping ratio D, 0..10 [paper: 0.7].")
@click.option("--mass", type=float, default=None, help="Virtual mass in kg (replaces --omega0 or --stiffness).")
@click.option("--rate", type=float, default=paper.SERVO_BUS_RATE_HZ, show_default=True,
              help="Control rate in Hz, 0.1..1000 (one RK4 step per tick).")
@click.option("--time-scale", type=float, default=model.default_time_scale, show_default="the impedance controller's",
              help="Virtual seconds integrated per real second, 0.1..100 (1: literal; OpenSHC uses 25).")
@click.option("--stride-hz", type=float, default=1.0, show_default=True,
              help="Stride frequency of the gait in Hz, 0.01..10.")
@click.option("--ground-stiffness", type=float, default=None,
              help="Ground + foot stiffness in N/m, 1e2..1e9, in series with the servo spring [rigid].")
@click.option("--read-delay-ticks", type=int, default=1, show_default=True,
              help="Control ticks between the servo's current sample and its use (ASSUMPTION).")
@click.option("--friction-scale", type=float, default=1.0, show_default=True,
              help="Factor on the gearbox friction (BAM, arXiv 2410.08650), 0..10; 0: frictionless.")
@click.option("--p-gain", type=float, default=850.0, show_default=True,
              help="Servo Position P Gain (control table), 1..16383.")
@click.option("--delay-ticks", type=int, default=2, show_default=True,
              help="Analyse force-estimation delays of 0..N control ticks.")
@click.option("--grid", is_flag=True, help="Also tabulate and map a grid of omega0 and D.")
@click.option("--controller", default=None, help="Analyse a leg plug-in's impedance, every stiffness its schedule "
              "reaches (e.g. adaptive_impedance); replaces --stiffness/--omega0/--damping/--mass/--time-scale.")
@click.option("--param", "params", multiple=True, metavar="KEY=VALUE",
              help="A parameter of --controller's plug-in, e.g. --param c_soft_n_per_m=800 (repeatable).")
@out_folder_option(dest="out", required=True, help="Output folder (new, empty or an earlier result with --overwrite).")
def impedance(stiffness, omega0, damping, mass, rate, time_scale, stride_hz, ground_stiffness, read_delay_ticks,
              friction_scale, p_gain, delay_ticks, grid, controller, params, out):
    """Bode plot, step response, pole-zero map and figures of the virtual impedance (eq. 20)."""
    from weaver_sandbox.core.analysis import summary
    from weaver_sandbox.io.results import atomic_write_json, staged_directory
    from weaver_sandbox.viz import analysis as figures

    if controller is None and params:
        raise UserInputError("--param needs --controller")
    if controller is not None and any(v is not None for v in (stiffness, omega0, damping, mass)):
        raise UserInputError("--controller takes the impedance from the plug-in: drop --stiffness/--omega0/"
                             "--damping/--mass (use --param)")
    models = model.plugin_models(controller, params) if controller else None
    imp = models[0] if models else model.resolve_impedance(stiffness, omega0, damping, mass, time_scale)
    check_number("--rate", rate, unit="Hz")
    check_number("--stride-hz", stride_hz, unit="Hz")
    check_range("--rate", rate, model.RATE_RANGE_HZ, unit="Hz", why="one RK4 step per tick; the servo bus runs 38 Hz")
    check_range("--stride-hz", stride_hz, model.STRIDE_RANGE_HZ, unit="Hz", why="a walking hexapod's stride frequency")
    model.check_samples(models or [imp], rate)
    chain = model.sensing_chain(read_delay_ticks, friction_scale, p_gain, ground_stiffness)
    if not 0 <= delay_ticks <= model.MAX_DELAY_TICKS:
        raise UserInputError(f"--delay-ticks must be between 0 and {model.MAX_DELAY_TICKS}, got {delay_ticks}")
    with staged_directory(out) as stage:
        lines = []
        if models:
            imp, lines = analyse_schedule(models, rate, chain, stage)
        report = summary.analyse(imp, rate_hz=rate, stride_hz=stride_hz, max_delay_ticks=delay_ticks, chain=chain)
        for name in ("bode", "step", "pzmap", "delay", "sensing"):
            _save_fig(getattr(figures, f"{name}_figure")(imp, report), stage / f"{name}.png")
        if grid:
            write_grid(stage, imp, report)
        atomic_write_json(stage / "impedance.json", report)
    for line in [*lines, *summary.summary_lines(report)]:
        click.echo(line)
    click.echo(f"wrote {out}")


@analyze.command("bridge")
@click.option("--force-n", type=float, default=None, help="Load step on the body in N (a payload of F/g) "
              "[default 30].")
@click.option("--time-scale", type=float, default=None, help="Virtual seconds per real second of eq. 20 "
              "[the scenario's: 3].")
@click.option("--stiffness", type=float, default=None, help="Virtual stiffness c in N/m [the scenario's: 1044].")
@click.option("--omega0", type=float, default=None, help="Natural frequency of eq. 20 in 1/s [the scenario's: 0.89].")
@click.option("--damping", type=float, default=None, help="Damping ratio D [the scenario's: 0.7].")
@click.option("--t0", "t0_s", type=float, default=None, help="Time of the load step in s, 0.5..20 [auto: after the "
              "start transient].")
@click.option("--window", "window_s", type=float, default=None,
              help="Time recorded after the step in s, 0.2..30 [auto: three settling times].")
@click.option("--tol", type=float, default=None, help="Settling band as a fraction of the final value [0.05].")
@click.option("--scenario", default=None, help="Bench scenario (name or YAML file) [impedance_bench].")
@click.option("--set", "sets", multiple=True, metavar="KEY=VALUE", help="Override a scenario key, e.g. --set "
              "sim.servo.p_gain=1700 (repeatable).")
@out_folder_option(dest="out", required=True, help="Output folder (new, empty or an earlier result with --overwrite).")
def bridge(force_n, time_scale, stiffness, omega0, damping, t0_s, window_s, tol, scenario, sets, out):
    """Load step on the standing simulated robot vs the analytic step response of eq. 20."""
    from weaver_sandbox.cli.common import load_scenario_or_exit
    from weaver_sandbox.io.results import atomic_write_json, atomic_write_text, staged_directory
    from weaver_sandbox.studies.bridge import bench, compare, response, text
    from weaver_sandbox.viz import bridge as figure

    force = bench.DEFAULT_FORCE_N if force_n is None else force_n
    check_number("--force-n", force, unit="N")
    if force > bench.MAX_FORCE_N:
        raise UserInputError(f"--force-n must be <= {bench.MAX_FORCE_N:g} N (the servos would stall), got {force:g}")
    check_number("--stiffness", stiffness, unit="N/m")
    check_number("--omega0", omega0, unit="1/s")
    check_number("--damping", damping, allow_equal=True, why=" (D < 0 is negative damping)")
    check_number("--time-scale", time_scale)
    model.check_impedance_ranges(stiffness, omega0, damping, time_scale)
    check_number("--window", window_s, minimum=0.2, allow_equal=True, unit="s")
    check_number("--t0", t0_s, minimum=2 * bench.PRE_WINDOW_S, allow_equal=True, unit="s",
                  why=" (a reference window precedes the step)")
    check_range("--window", window_s, (0.2, model.MAX_WINDOW_S), unit="s", why="simulated time after the step")
    check_range("--t0", t0_s, (2 * bench.PRE_WINDOW_S, model.MAX_T0_S), unit="s", why="simulated time before the step")
    tol = response.DEFAULT_TOL if tol is None else tol
    if not (math.isfinite(tol) and 0.0 < tol < 1.0):
        raise UserInputError(f"--tol must be a fraction in (0, 1), got {tol:g}")
    overrides = list(sets)
    for key, value in (("c_virt_n_per_m", stiffness), ("omega0_rad_s", omega0), ("damping_ratio", damping),
                       ("time_scale", time_scale)):
        if value is not None:
            overrides.append(f"controller.leg_params.{key}={value!r}")
    sc = load_scenario_or_exit(scenario or bench.BENCH_SCENARIO, overrides)
    params = bench.bench_params(sc)
    model.check_bench_times(params, t0_s, window_s)
    rec = bench.run_bench(sc, force, t0_s, window_s)
    report = compare.compare(rec, params, tol)
    cols = response.series_columns(rec)
    lines = [",".join(cols)] + [",".join(repr(float(v)) for v in row) for row in zip(*cols.values(), strict=True)]
    with staged_directory(out) as stage:
        _save_fig(figure.bridge_figure(rec, params, report), stage / "bridge.png")
        atomic_write_json(stage / "bridge.json", compare.report_json(report))
        atomic_write_text(stage / "bridge_series.csv", "\n".join(lines) + "\n")
    for line in text.summary_lines(report):
        click.echo(line)
    click.echo(f"wrote {out}")
