# %% [markdown]
# # Tutorial 06 -- cost of transport and stability from real (short) runs; one row of table V
#
# What you learn:
#   1. the cost of transport CoT = U I / (m g v) (eq. 22) as one number per run and as a sliding-window
#      signal, and why it shoots to infinity whenever the robot stands still;
#   2. reproducing the 10 deg row of table V (walking up): position control only vs impedance + inclination
#      control, a few runs each, with the paper's numbers beside -- and an honest list of the differences;
#   3. the percentage reduction of variance S_i (eq. 23), the paper's new stability criterion, between
#      the two controllers on a field of wooden blocks (like the testbed's segment A), pooled over a few
#      runs, together with the phase planes of fig. 13;
#   4. the proprioceptive roughness R_a (centre-line average of the stance feet heights from forward
#      kinematics) and what it really measures: blocks, but also a plain slope;
#   5. the Normalized Energy Stability Margin (NESM, Hirose 2001) per tick: how much energy a push must
#      add to tip the robot over, and whether the inclination controller's body shift raises it.
#
# As a script, from the repository root:
#
# ```
# Run:  python tutorials/06_cost_of_transport_and_stability.py --out results/tutorial_06   (four PNGs)
#       add --quick: every step, fewer seeds, shorter runs (what the tests run; the numbers then mean little)
# ```

# %%
import argparse
from dataclasses import dataclass
from pathlib import Path

from weaver_sandbox.viz.notebook import headless_unless_notebook, show, tutorial_args

headless_unless_notebook()  # a script draws into files (Agg); a notebook shows the figures inline
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from weaver_sandbox.config.scenario import load_scenario  # noqa: E402
from weaver_sandbox.core import metrics as mt  # noqa: E402
from weaver_sandbox.core.robot import WEAVER  # noqa: E402
from weaver_sandbox.studies.runner import run_scenario  # noqa: E402
from weaver_sandbox.viz import plots  # noqa: E402

OUT_DIR = "results/tutorial_06"
# Two controllers, as in table V: (label, leg plug-in, inclination on?)
CONTROLLERS = (("position only", "position", False), ("impedance + inclination", "impedance", True))
# Table V, 10 deg row (walking up): CoT mean and standard deviation.
PAPER_TABLE_V_10 = {"position only": {"cot": (30.36, 3.74)}, "impedance + inclination": {"cot": (25.0, 2.0)}}
# The paper's S_i on its multi-terrain testbed (one position run vs 15 impedance + inclination runs), %.
PAPER_S = {"segment A": (58.51, 63.66), "segments B-D": (88.01, 73.86)}


# %%
@dataclass(frozen=True)
class Scope:
    """How much the tutorial simulates: the seeds per controller and the length of each run (s of simulated
    time) on the slope and on the blocks, and the windows (s) judged in them. FULL is the tutorial; QUICK
    (--quick) runs every step with fewer seeds and shorter runs."""

    # a few runs per controller, like the paper's repetitions (each seed varies noise, start, servos)
    seeds: tuple[int, ...] = (0, 1)
    slope_s: float = 8.0  # simulated seconds on the slope
    blocks_s: float = 8.0
    blocks_seeds: tuple[int, ...] = (0, 1, 2)  # each seed is another random block layout

    @property
    def steady(self) -> tuple[float, float]:
        """s, on the slope: after the start ramp, before the stop ramp."""
        return 2.5, self.slope_s - 1.5

    @property
    def blocks_window(self) -> tuple[float, float]:
        """s, on the blocks: on the field, walking steadily."""
        return 2.0, self.blocks_s - 1.5


FULL = Scope()
QUICK = Scope(seeds=(0,), slope_s=5.0, blocks_s=5.0, blocks_seeds=(0, 1))  # windows 2.5-3.5 s and 2-3.5 s


# %%
def slope_run(leg, inclination, seed, duration_s):
    """2. The built-in slope_10 scenario, started 0.5 m up the incline so every tick is on the slope."""
    sc = load_scenario("slope_10", [f"controller.leg={leg}", f"controller.inclination={str(inclination).lower()}",
                                    "terrain.run_up_m=-0.5", "goal.distance_m=null", f"duration_s={duration_s}",
                                    f"seed={seed}"])
    return run_scenario(sc)


# %%
def blocks_run(leg, inclination, seed, duration_s):
    """3.-4. The flat scenario with its terrain replaced by a field of blocks 0.5-4 cm high from x = 0.3 m
    (a whole section is replaced by one override whose value is a YAML mapping)."""
    sc = load_scenario("flat", [f"controller.leg={leg}", f"controller.inclination={str(inclination).lower()}",
                                "terrain={type: blocks, start_x_m: 0.3, length_m: 1.0, min_height_m: 0.005, "
                                "max_height_m: 0.04}", f"duration_s={duration_s}", f"seed={seed}"])
    return run_scenario(sc)


# %%
def print_table_v(steady, scope):
    """2. The table V row, sandbox beside paper, and the relative reduction the paper highlights."""
    print(f"\nTable V, 10 deg, walking up (steady part {scope.steady[0]:g}-{scope.steady[1]:g} s, "
          f"{len(scope.seeds)} run{'s' if len(scope.seeds) > 1 else ''} each):")
    print(f"{'controller':26s}{'power W':>9s}{'v m/s':>8s}{'CoT sandbox':>17s}{'CoT paper':>17s}")
    cots = {}
    for label, _, _ in CONTROLLERS:
        rows = steady[label]
        c = np.array([r["cot"] for r in rows])
        cots[label] = c.mean()
        paper = PAPER_TABLE_V_10[label]["cot"]
        print(f"{label:26s}{np.mean([r['mean_power_w'] for r in rows]):9.1f}"
              f"{np.mean([r['mean_velocity_mps'] for r in rows]):8.3f}{c.mean():10.2f} +- {c.std():4.2f}"
              f"{paper[0]:10.2f} +- {paper[1]:4.2f}")
    ours = 100 * (1 - cots["impedance + inclination"] / cots["position only"])
    print(f"CoT reduction: {ours:.0f} % in the sandbox, {100 * (1 - 25.0 / 30.36):.0f} % in the paper.")
    slip = {label: 1000 * np.mean([r["foot_slip_m"] for r in steady[label]]) for label, _, _ in CONTROLLERS}
    torque = {label: max(r["torque_limit_hit_fraction"] for r in steady[label]) for label, _, _ in CONTROLLERS}
    pos_slip, imp_slip = slip["position only"], slip["impedance + inclination"]
    print(f"Differences, honestly:\n (i) the sandbox CoT is x{cots['position only'] / 30.36:.2f} of the paper's here, "
          "and below the paper's on flat ground too (tutorial 04): the real robot pays far more for climbing;\n"
          " (ii) the paper names slipping and torque limits as the position controller's trouble on slopes; here its "
          f"feet slip {pos_slip:.1f} mm per stance (impedance + inclination: {imp_slip:.1f} mm) and the largest share\n"
          f"     of joint samples at the torque limit is {max(torque.values()):.0%}, so the benefit of inclination "
          "control is smaller than on the real robot;\n"
          " (iii) the runs differ in sensor noise, start pose (+-3 cm, +-3 deg) and servo units (+-10 % k_t and R, "
          "docs/parameters.md) on a perfect plane, so the sandbox's spread is small, while the paper's +- includes a "
          "human joystick operator, the battery and the carpet.")


# %%
def fig_cot_over_time(slope, out, steady_window):
    """1. CoT over a sliding 2 s window: one number per run hides where the energy goes."""
    fig, ax = plt.subplots(figsize=(10, 4.5))
    for k, (label, _, _) in enumerate(CONTROLLERS):
        for i, r in enumerate(slope[label]):
            s = r.series
            cot = mt.cot_sliding_window(s["t_s"], mt.total_power_w(s["servo_power_w"]), s["body_pos_m"], 2.0)
            ax.plot(s["t_s"], cot, color=f"C{k}", lw=1, alpha=0.8, label=label if i == 0 else None)
        ax.axhline(PAPER_TABLE_V_10[label]["cot"][0], color=f"C{k}", ls="--", lw=1, label=f"paper, {label}")
    ax.axvspan(*steady_window, color="0.92", zorder=0, label="steady part")
    ax.set(ylim=(0, 60), xlabel="time (s)", ylabel="CoT over a 2 s window (-)",
           title="10 deg slope, walking up: CoT = E / (m g d) in a sliding window; it rises toward infinity as "
                 "the robot slows at both ends")
    ax.title.set_fontsize(10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, ncol=3, loc="upper center")
    fig.tight_layout()
    show(fig, out / "06_cot_over_time.png")


# %%
def ra_and_nesm(series):
    """4.-5. Per-tick R_a (m) and NESM (m), from the metrics module's building blocks."""
    # R_a from what the robot itself knows: FK of its joints and its IMU (not the physics engine's truth).
    ra = mt.roughness_ra_m(series["foot_body_fk_m"], series["contact"], series["imu_roll_rad"],
                           series["imu_pitch_rad"])
    com = mt.com_world_m(series["body_pos_m"], series["body_rpy_rad"])  # CoM taken at the body centre
    nesm = mt.nesm_m(com, series["foot_world_m"], series["contact"])
    return ra, nesm


# %%
def fig_roughness_nesm(slope, blocks, out):
    """4.-5. R_a along x on blocks and on the slope; NESM over time on both (first run of each controller)."""
    fig, axes = plt.subplots(2, 2, figsize=(13, 7.5))
    terrain = blocks["position only"][0].scenario.terrain
    for k, (label, _, _) in enumerate(CONTROLLERS):
        for col, (where, runs) in enumerate((("blocks", blocks[label]), ("10 deg slope", slope[label][:1]))):
            for i, r in enumerate(runs):
                s = r.series
                ra, nesm = ra_and_nesm(s)
                x = s["body_pos_m"][:, 0]
                edges = np.arange(x.min(), x.max() + 0.1, 0.1)  # 10 cm bins of body x, as in fig. 12
                centres = 0.5 * (edges[:-1] + edges[1:])
                axes[0, col].plot(centres, 100 * mt.roughness_along_x(ra, x, edges), "o-", color=f"C{k}", ms=3,
                                  lw=1, alpha=0.7, label=label + (f" ({len(runs)} layouts)" if len(runs) > 1 else "")
                                  if i == 0 else None)
                if i == 0:
                    axes[1, col].plot(s["t_s"], 100 * nesm, color=f"C{k}", lw=0.8, alpha=0.8,
                                      label=f"{label}: mean {100 * nesm.mean():.1f} cm")
            axes[0, col].set_title(f"{where}: roughness R_a (stance feet, FK + IMU)", fontsize=10)
            axes[1, col].set_title(f"{where}: NESM per tick (first run)", fontsize=10)
    reach = WEAVER.legs[0].position_m[0] + 0.1  # the front feet touch down ~0.27 m ahead of the body centre
    axes[0, 0].axvspan(terrain.start_x_m - reach, terrain.start_x_m + terrain.length_m, color="0.92", zorder=0,
                       label="front feet on the block field")
    axes[0, 0].set_xlim(right=max(r.series["body_pos_m"][-1, 0] for runs in blocks.values() for r in runs) + 0.05)
    for ax in axes[0]:
        ax.set_xlabel("body x0 (m)")
    axes[0, 0].set_ylabel("R_a (cm), mean per 10 cm of x")
    axes[1, 0].set_ylabel("NESM (cm)")
    for ax in axes[1]:
        ax.set_xlabel("time (s)")
    for ax in axes.flat:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("R_a rises on the blocks, but a plain slope scores even higher (its height difference in the "
                 "gravity-aligned frame).\nNESM jumps up while all six feet touch (tripod switch) and drops to 0 when "
                 "fewer than three feet carry the robot.", fontsize=10)
    fig.tight_layout()
    show(fig, out / "06_roughness_nesm.png")


# %% [markdown]
# ## Options
# A script takes them from its command line (`--out DIR`, `--quick`);
# a notebook has none and takes them from `ARGV` in the next cell (tagged `parameters`: papermill and the
# tests replace it), e.g. `ARGV = ["--quick"]`.

# %% tags=["parameters"]
ARGV: list[str] = []  # the notebook's command line; a script reads sys.argv instead

# %%
parser = argparse.ArgumentParser(description="Tutorial 06 -- cost of transport and stability; one row of table V")
parser.add_argument("--out", default=OUT_DIR, help="folder for the PNGs")
parser.add_argument("--quick", action="store_true",
                    help="every step with fewer seeds and shorter runs, in under half the time (what the "
                         "test suite runs); the numbers then mean little")
args = tutorial_args(parser, ARGV)
scope = QUICK if args.quick else FULL
out = Path(args.out)
out.mkdir(parents=True, exist_ok=True)

# %% [markdown]
# ## 2. Table V, 10 deg: a few seeds per controller on the slope
# Table V has only the CoT; power and velocity are in the printout (they differ by a few %).

# %%
slope = {label: [slope_run(leg, inc, seed, scope.slope_s) for seed in scope.seeds]
         for label, leg, inc in CONTROLLERS}
steady = {label: [mt.summarize(r.series, window=scope.steady) for r in runs] for label, runs in slope.items()}
for label, runs in slope.items():
    print(f"{label}: {[r.status for r in runs]}, {sum(r.wall_time_s for r in runs):.1f} s wall")
print_table_v(steady, scope)
show(plots.plot_metric_comparison(steady, paper=PAPER_TABLE_V_10, metrics=("cot",),
                                  title="Table V, 10 deg walking up:\nsandbox (steady part) vs paper"),
     out / "06_table_v_10deg.png", dpi=120)

# %% [markdown]
# ## 1. CoT over a sliding window

# %%
fig_cot_over_time(slope, out, scope.steady)

# %% [markdown]
# ## 5. NESM on the slope
# The mean NESM mixes two situations: the short six-feet moments (high margin) and the tripod stances (three
# feet, the low margin that matters). Judge the body shift of eq. 17 by the tripod stances.

# %%
for label, runs in slope.items():
    _, nesm = ra_and_nesm(runs[0].series)
    tripod = runs[0].series["contact"].sum(axis=1) == 3
    print(f"10 deg slope, {label:24s}: NESM mean {100 * nesm.mean():.1f} cm, median in tripod stance "
          f"{100 * np.median(nesm[tripod]):.1f} cm")

# %% [markdown]
# ## 3. S_i on blocks
# Eq. 23 with position control as the "unstabilised" reference, each group's roll and pitch samples pooled over
# its runs (the paper pools 15 impedance runs against one position run).

# %%
blocks = {label: [blocks_run(leg, inc, seed, scope.blocks_s) for seed in scope.blocks_seeds]
          for label, leg, inc in CONTROLLERS}
series = {label: [r.series for r in runs] for label, runs in blocks.items()}
s_i = mt.variance_reduction_runs(series["impedance + inclination"], series["position only"],
                                 window=scope.blocks_window)
wall = sum(r.wall_time_s for runs in blocks.values() for r in runs)
print(f"\nblocks ({len(scope.blocks_seeds)} layouts x {scope.blocks_s:g} s per controller, {wall:.1f} s wall): "
      f"S_roll = {s_i['s_roll_pct']:.0f} %, S_pitch = {s_i['s_pitch_pct']:.0f} %")
for seg, (r_, p_) in PAPER_S.items():
    print(f"  paper, testbed {seg}: S_roll = {r_:.1f} %, S_pitch = {p_:.1f} % (much rougher ground, 15 runs)")
for label, runs in blocks.items():
    ms = [mt.summarize(r.series, window=scope.blocks_window) for r in runs]
    mean = {k: np.mean([m[k] for m in ms]) for k in ("cot", "roll_var_rad2", "pitch_var_rad2", "roughness_ra_m",
                                                      "nesm_mean_m")}
    std_deg = {k: np.degrees(np.sqrt(mean[f"{k}_var_rad2"])) for k in ("roll", "pitch")}
    print(f"  {label:25s} CoT {mean['cot']:5.1f}  roll std {std_deg['roll']:.2f} deg  pitch std "
          f"{std_deg['pitch']:.2f} deg  R_a {100 * mean['roughness_ra_m']:.2f} cm  "
          f"NESM {100 * mean['nesm_mean_m']:.1f} cm")
print("  Not the same ground: these blocks are 0.5-4 cm high, segment A's reach 113 % of the body height "
      "(exercise (d)).")

# %%
show(plots.plot_phase_planes({label: series[label][:1] for label in series},
                             title=f"Blocks (first layout): roll and pitch phase planes like fig. 13; pooled over "
                                   f"{len(scope.blocks_seeds)} layouts S_roll = {s_i['s_roll_pct']:.0f} %, "
                                   f"S_pitch = {s_i['s_pitch_pct']:.0f} %"),
     out / "06_phase_planes_blocks.png", dpi=120)

# %% [markdown]
# ## 4.-5. R_a along x and NESM over time

# %%
fig_roughness_nesm(slope, blocks, out)
print(f"wrote {sorted(p.name for p in out.glob('06_*.png'))} to {out}")

# %% [markdown]
# ## Exercise
# (a) Reproduce the 20 deg row of table V (load "slope_20" the same way). The paper's position controller
#     nearly fails there (CoT 301.9 +- 148.35): does the sandbox's? Look at foot_slip_m and
#     torque_limit_hit_fraction in the metrics, and raise the angle until it does fail.
#
# (b) S_i depends on what you call "unstabilised". Compute it with impedance control *without* inclination
#     as the reference. Which of the two plug-ins contributes most of the reduction on the blocks?
#
# (c) R_a scores a plain slope as "rough". Change the attitude the heights are rotated by (ra_attitude="body"
#     in metrics.summarize, i.e. the body frame instead of the gravity-aligned one): what does R_a measure
#     now on the slope, and on the blocks? Which definition would you use to adapt the impedance to the terrain?
#
# (d) Does S_i grow with the roughness? Raise max_height_m of the blocks (0.04 -> 0.06 -> 0.08) and plot
#     S_roll and S_pitch against it. Where does the position controller start to get stuck (status, distance)?
