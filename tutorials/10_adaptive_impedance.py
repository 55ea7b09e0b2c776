# %% [markdown]
# # Tutorial 10 -- designing an adaptive impedance: from the contact-loop analysis to the comparison
#
# The paper ends with its limitation: "a high stiffness setting is desirable for flat hard terrain while
# a low stiffness is desirable for uneven or soft terrain", and it already estimates the roughness R_a
# from the foot tips (fig. 12). The ``adaptive_impedance`` leg plug-in schedules c_virt from that R_a
# and the estimated inclination (weaver_sandbox/core/controllers/adaptive_impedance.py).
#
# What you learn:
#   1. the schedule's stability before any robot moves: the contact loop's gain margin (sensing chain
#      included) at every stiffness the schedule can reach, and a schedule `weaver analyze impedance`
#      refuses (one line, exit code 2) because its soft end leaves the stable region;
#   2. what the schedule sees: one run from the testbed's flat pad into segment A, c_virt and R_a over x;
#   3. the comparison: position, fixed impedance and adaptive impedance (both with inclination control)
#      on flat, slope_20 and testbed with `weaver compare`, CoT per testbed segment, and the schedule
#      along the testbed beside R_a like fig. 12.
#
# As a script, from the repository root:
#
# ```
# Run:  python tutorials/10_adaptive_impedance.py --out results/tutorial_10          (reduced scope)
#       python tutorials/10_adaptive_impedance.py --out results/tutorial_10 --quick  (shorter still: what the tests run)
#       python tutorials/10_adaptive_impedance.py --out results/tutorial_10 --full   (5 runs, full length: hours)
#       python tutorials/10_adaptive_impedance.py --out DIR --from COMPARE_DIR         (figures of an earlier compare)
# The comparison from a shell, in the repository root:
#       weaver compare flat slope_20 testbed --runs 5 --out results/adaptive \\
#           --controllers position,impedance+inclination,adaptive_impedance+inclination
# ```

# %%
import argparse
import json
from dataclasses import dataclass
from pathlib import Path

from weaver_sandbox.viz.notebook import headless_unless_notebook, show, tutorial_args

headless_unless_notebook()  # a script draws into files (Agg); a notebook shows the figures inline
import numpy as np  # noqa: E402
from click.testing import CliRunner  # noqa: E402

from weaver_sandbox.cli import main as weaver_cli  # noqa: E402
from weaver_sandbox.config.scenario import load_scenario  # noqa: E402
from weaver_sandbox.core.analysis import schedule  # noqa: E402
from weaver_sandbox.core.controllers import registry  # noqa: E402
from weaver_sandbox.sim.terrain.testbed import TestbedTerrain  # noqa: E402
from weaver_sandbox.studies.runner import run_scenario  # noqa: E402
from weaver_sandbox.viz.analysis import schedule_figure  # noqa: E402
from weaver_sandbox.viz.schedule_plots import plot_stiffness_schedule, read_series_csv  # noqa: E402

OUT_DIR = "results/tutorial_10"
SETS = "position,impedance+inclination,adaptive_impedance+inclination"
SCENARIOS = ("flat", "slope_20", "testbed")
ADAPTIVE = "adaptive_impedance + inclination"


# %%
@dataclass(frozen=True)
class Scope:
    """How much the tutorial simulates: the testbed run of step 2 (s of simulated time), and compare's runs per
    controller set and scenario, their length (s of simulated time; None: each scenario's own) and whether compare
    draws its own figures. DEFAULT is the reduced scope the script runs without flags; FULL (--full) the 5-run,
    full-length comparison; QUICK (--quick) every step shorter still."""

    testbed_s: float = 7.0
    runs: int = 1
    duration_s: float | None = 3.0
    plots: bool = False


DEFAULT = Scope()
FULL = Scope(runs=5, duration_s=None, plots=True)
QUICK = Scope(testbed_s=4.0, duration_s=2.5)


# %%
def analyse(out: Path):
    """1. Every reachable stiffness on the contact loop; then a schedule the command refuses."""
    params = registry.load("adaptive_impedance").Params()
    models = [params.model(c) for c in params.reachable_stiffness_n_per_m()]
    points = schedule.schedule_points(models, rate_hz=38.0)
    for line in schedule.schedule_lines(points):
        print(line)
    # With omega0 and D held, m and b scale with c: the loop gain k_e / c falls as c rises, so the soft
    # end is the critical one. The paper's 1044 N/m keeps the project's margin of 2; softer does not.
    show(schedule_figure(points, models), out / "10_schedule_margins.png")
    bad = CliRunner().invoke(weaver_cli, ["analyze", "impedance", "--controller", "adaptive_impedance",
                                          "--param", "c_soft_n_per_m=600", "--out", str(out / "refused")])
    print(f"weaver analyze impedance --controller adaptive_impedance --param c_soft_n_per_m=600 -> exit "
          f"{bad.exit_code}: {bad.output.strip()}")


# %%
def what_it_sees(out: Path, testbed_s: float):
    """2. One run from the flat pad into segment A: the schedule softens as the front feet reach the blocks."""
    p = registry.load("adaptive_impedance").Params()
    sc = load_scenario("testbed", ["controller.leg=adaptive_impedance", f"duration_s={testbed_s:g}"])
    r = run_scenario(sc)
    s = r.series
    x = s["body_pos_m"][:, 0]
    soft = np.flatnonzero(s["c_virt_n_per_m"] < 0.5 * (p.c_soft_n_per_m + p.c_stiff_n_per_m))
    where = f"x0 = {x[soft[0]]:.2f} m" if soft.size else "not within the run"
    print(f"testbed, {testbed_s:g} s: {r.status}; c_virt from {s['c_virt_n_per_m'][0]:.0f} to "
          f"{s['c_virt_n_per_m'][-1]:.0f} N/m, "
          f"half-way at {where} (segment A starts at x0 = {r.segments['A'][0]:.2f} m; the front feet lead "
          "the body centre by about 0.25 m)")
    fig = plot_stiffness_schedule({ADAPTIVE: [s]}, bin_edges_m=np.arange(-0.1, 1.0, 0.05), segments=r.segments,
                                  ra_thresholds_m=(p.ra_stiff_m, p.ra_soft_m),
                                  stiffness_bounds_n_per_m=(p.c_soft_n_per_m, p.c_stiff_n_per_m),
                                  title="adaptive impedance entering segment A")
    show(fig, out / "10_schedule_first_steps.png", dpi=120)


# %%
def compare(out: Path, scope: Scope) -> Path:
    """3. `weaver compare` in this process through click's test runner (the shell command of the docstring)."""
    folder = out / "compare"
    args = ["compare", *SCENARIOS, "--controllers", SETS, "--out", str(folder), "--overwrite", "--workers", "2"]
    args += ["--runs", str(scope.runs)]
    if scope.duration_s is not None:
        args += ["--duration", str(scope.duration_s)]
    if not scope.plots:
        args += ["--no-plots"]
    print("weaver " + " ".join(args))
    result = CliRunner().invoke(weaver_cli, args, catch_exceptions=False)
    print(result.output[-4000:])
    if result.exit_code != 0:
        raise SystemExit(f"weaver compare failed with exit code {result.exit_code}")
    return folder


# %%
def _runs(folder: Path, scenario: str):
    """{set label: [(metrics, run folder), ...]} of one scenario in a compare folder."""
    out = {}
    for d in sorted((folder / "runs" / scenario).glob("*/run*")):
        m = json.loads((d / "metrics.json").read_text())
        out.setdefault(d.parent.name, []).append((m, d))  # the set's folder name, e.g. impedance_inclination
    return out


# %%
def _num(v, digits: int = 3) -> str:
    return "-" if v is None else (v if isinstance(v, str) else f"{v:.{digits}g}")


# %%
def _stats(values) -> str:
    """Mean +- sample std of the finite values (a stuck run's "inf" counted apart)."""
    v = np.array([float(x) for x in values if x is not None and x != "inf"])
    n_inf = sum(1 for x in values if x == "inf")
    text = f"{v.mean():.3g} +- {v.std(ddof=1) if v.size > 1 else 0.0:.2g}" if v.size else "-"
    return text + (f" (+{n_inf} inf)" if n_inf else "")


# %%
def report(folder: Path, out: Path):
    """CoT ratios on flat, traversals, S_i and CoT per segment on the testbed, and the fig.-12-like plot."""
    data = json.loads((folder / "comparison.json").read_text())
    for sc, by_label in data["summary"].items():
        for label, s in by_label.items():
            c = s["metrics"]["cot"]
            print(f"{sc:>9}  {label:<34} CoT {_num(c['mean'])} +- {_num(c['std'], 2)}  runs {s['statuses']}")
    for sc, by_label in data.get("variance_reduction_pct", {}).items():
        for label, parts in by_label.items():
            text = ", ".join(f"{part} {_num(v['s_roll_pct'])}/{_num(v['s_pitch_pct'])}" for part, v in parts.items())
            print(f"S_roll/S_pitch (%) against {data['reference']}, {sc}, {label}: {text}")
    runs = _runs(folder, "testbed")
    for label, items in runs.items():
        segs = sorted({k for m, _ in items for k in m.get("segments", {})})
        per = {k: _stats([m["segments"][k]["cot"] for m, _ in items if k in m.get("segments", {})]) for k in segs}
        print(f"testbed {label}: CoT per segment {per}")
    if runs:
        groups = {label: [read_series_csv(d / "series.csv") for _, d in items] for label, items in runs.items()}
        edges = TestbedTerrain.X_EDGES_M  # the testbed's segments A-D along x0 (m)
        segments = dict(zip("ABCD", zip(edges[:-1], edges[1:], strict=True), strict=True))
        p = registry.load("adaptive_impedance").Params()
        fig = plot_stiffness_schedule(groups, bin_edges_m=np.arange(0.0, 5.41, 0.1), segments=segments,
                                      ra_thresholds_m=(p.ra_stiff_m, p.ra_soft_m),
                                      stiffness_bounds_n_per_m=(p.c_soft_n_per_m, p.c_stiff_n_per_m))
        show(fig, out / "10_schedule_along_testbed.png", dpi=120)


# %% [markdown]
# ## Options
# A script takes them from its command line (`--out DIR`, `--quick` or `--full`, `--from DIR`);
# a notebook has none and takes them from `ARGV` in the next cell (tagged `parameters`: papermill and the
# tests replace it), e.g. `ARGV = ["--quick"]`.
#
# The code cells below run only `if __name__ == "__main__"`, true in a script and in a notebook: `weaver compare`
# starts worker processes that re-import this file (multiprocessing's spawn) and must find only its definitions.

# %% tags=["parameters"]
ARGV: list[str] = []  # the notebook's command line; a script reads sys.argv instead

# %%
if __name__ == "__main__":
    parser = argparse.ArgumentParser(description="Tutorial 10 -- designing an adaptive impedance")
    parser.add_argument("--out", default=OUT_DIR, help="folder for the PNGs")
    size = parser.add_mutually_exclusive_group()
    size.add_argument("--full", action="store_true", help="the 5-run, full-length comparison (hours)")
    size.add_argument("--quick", action="store_true",
                      help="every step with a shorter testbed run and shorter compare runs, in about two thirds "
                           "of the default's time (what the test suite runs); the numbers then mean little")
    parser.add_argument("--from", dest="from_dir", default=None, help="only the report of an earlier compare folder")
    a = tutorial_args(parser, ARGV)
    scope = FULL if a.full else QUICK if a.quick else DEFAULT
    out = Path(a.out).resolve()
    out.mkdir(parents=True, exist_ok=True)

# %% [markdown]
# ## 1. The schedule's stability before any robot moves
# With omega0 and D held, m and b scale with c: the loop gain k_e / c falls as c rises, so the soft end is the
# critical one. The paper's 1044 N/m keeps the project's margin of 2; softer does not.

# %%
if __name__ == "__main__" and not a.from_dir:
    analyse(out)

# %% [markdown]
# ## 2. What the schedule sees: one run from the flat pad into segment A

# %%
if __name__ == "__main__" and not a.from_dir:
    what_it_sees(out, scope.testbed_s)

# %% [markdown]
# ## 3. The comparison (`--from DIR`: only the report of an earlier compare folder)

# %%
if __name__ == "__main__":
    report(Path(a.from_dir) if a.from_dir else compare(out, scope), out)
    print(f"wrote {sorted(p.name for p in out.glob('10_*.png'))} to {out}")

# %% [markdown]
# ## Exercise
# (a) Make the schedule stiffen as fast as it softens (weaver compare ... --set
#     controller.leg_params.stiffen_rate_per_s=1.5). Does it chatter between segments B and C? Count the
#     switches (the plug-in's telemetry schedule_switches, or the c_virt column of a run's series.csv).
#
# (b) Move ra_soft_m below the flat-ground noise floor of R_a (about 0.5 mm here): what happens on flat ground?
#
# (c) Let the schedule also lower D on rough ground. Which line of `weaver analyze impedance` tells you whether
#     that is safe?
