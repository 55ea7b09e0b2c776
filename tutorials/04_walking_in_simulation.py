# %% [markdown]
# # Tutorial 04 -- walking in simulation: one scenario, two leg controllers, and what the numbers mean
#
# What you learn:
#   1. a scenario file (scenarios/flat.yaml) describes one repeatable run; overrides such as
#      "controller.leg=impedance" change one key and are validated exactly like the file;
#   2. run_scenario() simulates it headless and returns a RunResult: a status, the time series
#      (one row per 38 Hz control tick, see ARCHITECTURE.md) and the metrics of section IV-A;
#   3. reading the metrics: distance, velocity, electrical power, cost of transport (eq. 22, checked
#      by hand from the series), roll/pitch variance -- over the whole run and over the steady part
#      only (the command ramps up and down for 1 s at both ends);
#   4. the plots: body roll and pitch over time, and the foot heights in the world (what the ground
#      sees) and in the body frame (what the robot's own joint encoders see): with impedance control
#      the stance feet yield, so the body frame view is no longer flat;
#   5. how close this is to the paper's flat-terrain experiment (table IV) -- and why it differs.
#
# As a script, from the repository root:
#
# ```
# Run:  python tutorials/04_walking_in_simulation.py --out results/tutorial_04   (four PNGs)
#       add --quick for a first look: every step, shorter runs (what the tests run; the numbers then mean little)
# The same from a shell:  weaver run flat --duration 10 --controller impedance --out results/run/flat_imp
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
from weaver_sandbox.core.robot import GRAVITY_M_S2, WEAVER  # noqa: E402
from weaver_sandbox.studies.runner import run_scenario  # noqa: E402
from weaver_sandbox.viz import plots  # noqa: E402

OUT_DIR = "results/tutorial_04"


# %%
@dataclass(frozen=True)
class Scope:
    """How much the tutorial simulates: the length of each run and the stretch of it the foot-height figure
    shows, in s of simulated time. FULL is the tutorial; QUICK (--quick) runs every step with half-length runs."""

    duration_s: float = 10.0  # simulated seconds per run (~3-4 s of wall time each)
    foot_window_s: tuple[float, float] = (4.0, 7.0)  # s: the stretch of walking the foot-height figure shows

    @property
    def steady(self) -> tuple[float, float]:
        """s: after the 1 s start ramp has settled, before the 1 s stop ramp."""
        return 2.5, self.duration_s - 1.5


FULL = Scope()
QUICK = Scope(duration_s=5.0, foot_window_s=(2.0, 4.0))  # steady part 2.5-3.5 s
CONTROLLERS = ("position", "impedance")
# Table IV of the paper (flat carpet, three runs each): mean and standard deviation.
PAPER_TABLE_IV = {
    "position": {"mean_power_w": (124.2, 8.5), "mean_velocity_mps": (0.119, 0.0051), "cot": (15.2, 1.25)},
    "impedance": {"mean_power_w": (132.4, 9.5), "mean_velocity_mps": (0.103, 0.0035), "cot": (18.1, 1.61)},
}


# %%
def run(leg, scope):
    """1.-2. Load the built-in flat scenario with two overrides and simulate it."""
    sc = load_scenario("flat", [f"controller.leg={leg}", f"duration_s={scope.duration_s}"])
    result = run_scenario(sc)
    print(f"{leg:9s}: status {result.status}, {len(result.series['t_s'])} ticks of {1 / sc.sim.control_rate_hz:.4f} s,"
          f" {result.wall_time_s:.1f} s wall time")
    return result


# %%
def check_cot_by_hand(series, metrics):
    """3. Eq. (22), CoT = P / (m g v), recomputed from the raw series: it must match the metric."""
    t = series["t_s"]
    p_total = mt.total_power_w(series["servo_power_w"])  # servos + 12 W of on-board electronics
    energy_j = mt.interval_energy_j(t, p_total).sum()  # trapezoidal integral of P dt
    distance_m = series["body_pos_m"][-1, 0] - series["body_pos_m"][0, 0]  # the robot walks along x0
    cot = energy_j / (WEAVER.mass_kg * GRAVITY_M_S2 * distance_m)  # = P/(m g v) with P = E/T, v = d/T
    print(f"  by hand: E = {energy_j:.0f} J over d = {distance_m:.3f} m -> CoT = {cot:.2f} "
          f"(metrics['cot'] = {metrics['cot']:.2f})")


# %%
def print_metrics(whole, steady):
    """3. The headline metrics, whole run and steady part, next to table IV."""
    rows = [("distance_m", "distance (m)", 1.0), ("mean_velocity_mps", "velocity (m/s)", 1.0),
            ("mean_servo_power_w", "servo power (W)", 1.0), ("mean_power_w", "total power (W)", 1.0),
            ("cot", "CoT (-)", 1.0), ("roll_var_rad2", "roll var (deg^2)", np.degrees(1) ** 2),
            ("pitch_var_rad2", "pitch var (deg^2)", np.degrees(1) ** 2), ("nesm_mean_m", "mean NESM (cm)", 100.0)]
    head = "".join(f"{c + ' ' + part:>21s}" for c in CONTROLLERS for part in ("whole", "steady"))
    print(f"{'metric':20s}{head}{'paper pos / imp':>22s}")
    for key, label, scale in rows:
        cells = "".join(f"{scale * src[c][key]:21.4g}" for c in CONTROLLERS for src in (whole, steady))
        paper = [PAPER_TABLE_IV[c].get(key) for c in CONTROLLERS]
        ref = " / ".join(f"{p[0]:g}" for p in paper) if all(paper) else ""
        print(f"{label:20s}{cells}{ref:>22s}")


# %%
def fig_foot_heights(results, out, window, raised):
    """4. Foot heights of the left tripod's front leg and the right front leg, two views, both controllers;
    ``raised``: controller -> swings the obstacle reflex raised (count_raised_swings), named in the caption."""
    legs = (0, 3)  # front_left (leg 1) and front_right (leg 4): they are in different tripods
    fig, axes = plt.subplots(2, 2, figsize=(13, 6.5), sharex=True)
    for col, leg in enumerate(CONTROLLERS):
        s = results[leg].series
        t = s["t_s"]
        sel = (t >= window[0]) & (t <= window[1])
        for li, color in zip(legs, ("tab:blue", "tab:orange"), strict=True):
            name = f"leg {li + 1} ({WEAVER.legs[li].name.replace('_', ' ')})"
            z_world = 100 * s["foot_world_m"][sel, li, 2]  # what the ground sees (physics engine)
            z_body = 100 * s["foot_body_fk_m"][sel, li, 2]  # what the robot sees (FK of its encoders)
            axes[0, col].plot(t[sel], z_world, color=color, label=name)
            axes[1, col].plot(t[sel], z_body, color=color, label=name)
            # stance (foot touches the ground, from the physics engine) as a thick overlay
            axes[1, col].plot(t[sel], np.where(s["contact"][sel, li], z_body, np.nan), color=color, lw=4, alpha=0.4)
        axes[0, col].set_title(f"{leg} control")
        axes[0, col].set_ylabel("foot height z0 in the world (cm)")
        axes[1, col].set_ylabel("foot z1 in the body frame (cm)")
        axes[1, col].set_xlabel("time (s)")
        for ax in axes[:, col]:
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8, loc="upper right")
    axes[1, 0].sharey(axes[1, 1])
    fig.suptitle("Foot heights. Top: world (0 = on the floor). Bottom: body frame from FK, thick = in contact.\n"
                 "Position control keeps stance feet on one line under the body; impedance lets them yield a few mm.\n"
                 + reflex_caption(raised["impedance"]), fontsize=11)
    fig.tight_layout()
    show(fig, out / "04_foot_heights.png")


# %%
def reflex_caption(raised):
    """The caption's last line: what this run's impedance swings show about the obstacle reflex."""
    if raised:
        return f"The taller impedance swings are the obstacle reflex firing ({raised} raised swings, see the printout)"
    return "The obstacle reflex never fired: no impedance swing rose above the step height (see the printout)"


# %%
def count_raised_swings(series, step_height_m):
    """4. Swings whose highest point is > 1 cm above the gait's step height: the impedance plug-in's obstacle
    reflex raised them (|F_t| above its threshold during the swing, section III-B)."""
    leg, first, last = mt.contact_episodes(~series["contact"])  # swing episodes = episodes without contact
    peaks = np.array([series["foot_world_m"][a:b + 1, li, 2].max() for li, a, b in zip(leg, first, last, strict=True)])
    return int((peaks > step_height_m + 0.01).sum()), len(peaks)


# %%
def fig_power(results, out, steady):
    """3. Electrical power over time and the running CoT: where the energy goes."""
    fig, (ax_p, ax_v) = plt.subplots(2, 1, figsize=(11, 6), sharex=True)
    for leg, color in zip(CONTROLLERS, ("tab:blue", "tab:orange"), strict=True):
        s = results[leg].series
        t = s["t_s"]
        p = mt.total_power_w(s["servo_power_w"])
        ax_p.plot(t, p, color=color, lw=0.7, alpha=0.8, label=f"{leg}: mean {p.mean():.0f} W")
        ax_v.plot(t, 100 * s["body_vel_mps"][:, 0], color=color, lw=0.7, alpha=0.8, label=leg)
    for ax in (ax_p, ax_v):
        ax.axvspan(*steady, color="0.9", zorder=0, label="steady part")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="lower right")
    ax_p.set_ylabel("P = servos + 12 W electronics (W)")
    ax_v.set_ylabel("forward body velocity (cm/s)")
    ax_v.set_xlabel("time (s)")
    fig.suptitle("Power drawn from the 14.8 V supply and the body's forward velocity (1 s ramps at both ends)")
    fig.tight_layout()
    show(fig, out / "04_power_velocity.png")


# %% [markdown]
# ## Options
# A script takes them from its command line (`--out DIR`, `--quick`);
# a notebook has none and takes them from `ARGV` in the next cell (tagged `parameters`: papermill and the
# tests replace it), e.g. `ARGV = ["--quick"]`.

# %% tags=["parameters"]
ARGV: list[str] = []  # the notebook's command line; a script reads sys.argv instead

# %%
parser = argparse.ArgumentParser(description="Tutorial 04 -- walking in simulation: one scenario, two leg controllers")
parser.add_argument("--out", default=OUT_DIR, help="folder for the PNGs")
parser.add_argument("--quick", action="store_true",
                    help="every step with half-length runs, in about two thirds of the time (what the test suite "
                         "runs); the numbers then mean little")
args = tutorial_args(parser, ARGV)
scope = QUICK if args.quick else FULL
out = Path(args.out)
out.mkdir(parents=True, exist_ok=True)

# %% [markdown]
# ## 1.-2. Run the flat scenario with each leg controller

# %%
results = {leg: run(leg, scope) for leg in CONTROLLERS}
print("series:", ", ".join(f"{k}{tuple(v.shape)}" for k, v in results["position"].series.items()))

# %% [markdown]
# ## 3. The metrics: `result.metrics` covers the whole run; `summarize(window=...)` the steady part only

# %%
whole = {leg: r.metrics for leg, r in results.items()}
steady = {leg: mt.summarize(r.series, window=scope.steady) for leg, r in results.items()}
for leg, r in results.items():
    print(leg)
    check_cot_by_hand(r.series, r.metrics)
print_metrics(whole, steady)

# %% [markdown]
# ## 4. The plots
# The library's plots take `{label: [series, ...]}` groups, so several runs share one figure. Both controllers
# stay within a few tenths of a degree: on a flat floor there is nothing to stabilise, so a variance reduction
# S_i (eq. 23) between these two runs says little. Tutorial 06 measures it on rubble.

# %%
groups = {leg: [r.series] for leg, r in results.items()}
show(plots.plot_roll_pitch(groups, title="Flat floor: body roll and pitch (ground truth)"), out / "04_roll_pitch.png",
     dpi=120)

# %% [markdown]
# Foot heights in the world and in the body frame, and how many swings the impedance plug-in's obstacle reflex
# raised above the gait's step height.

# %%
raised = {}
for leg, r in results.items():
    raised[leg], n = count_raised_swings(r.series, r.scenario.gait.step_height_m)
    step_cm = 100 * r.scenario.gait.step_height_m
    print(f"{leg}: {raised[leg]} of {n} swings raised above the {step_cm:.0f} cm step height")
fig_foot_heights(results, out, scope.foot_window_s, raised)

# %% [markdown]
# On a flat floor the reflex has nothing to detect, and in this run it stays silent (the printout and the
# caption say how many swings it raised). If a stiffer spring or another threshold makes it fire here, it fires
# at lift-off, when the foot still carries its stance load and pushes sideways (see exercise (c)).

# %%
fig_power(results, out, scope.steady)

# %% [markdown]
# ## 5. The steady-state numbers beside table IV (open diamonds), and their ratios

# %%
show(plots.plot_metric_comparison({leg: [steady[leg]] for leg in CONTROLLERS}, paper=PAPER_TABLE_IV,
                                  title="Flat floor, steady part: sandbox (1 run) vs table IV"),
     out / "04_vs_table_iv.png", dpi=120)
for leg in CONTROLLERS:
    ratios = ", ".join(f"{k} x{steady[leg][k] / PAPER_TABLE_IV[leg][k][0]:.2f}" for k in PAPER_TABLE_IV[leg])
    print(f"sandbox / paper, {leg}: {ratios}")
d_cot = 100 * (steady["impedance"]["cot"] / steady["position"]["cot"] - 1)
print(f"impedance vs position CoT: {d_cot:+.0f} % here, {100 * (18.1 / 15.2 - 1):+.0f} % in table IV.")
print("The simulated robot draws about two thirds of the measured power: what the real one loses beyond the servo "
      "model\n(the paper: 'heat dissipated by the robot and other losses like friction') is missing here; and the "
      "paper's operator drove by joystick, not at exactly 0.1 m/s.")
print(f"wrote {sorted(p.name for p in out.glob('04_*.png'))} to {out}")

# %% [markdown]
# ## Exercise
# (a) Run both controllers on scenarios/rubble.yaml instead of flat (load_scenario("rubble", [...]),
#     keep duration_s short, e.g. 12). Which controller now has the smaller roll/pitch variance, and by how
#     much (eq. 23: metrics.variance_reduction_pct(imp_roll, pos_roll))?
#
# (b) The paper explains impedance control's higher CoT on flat ground by "additional movement of the legs
#     due to impact forces". Make the virtual spring softer ("controller.leg_params.c_virt_n_per_m=500") and
#     stiffer (3000): how do the body-frame foot heights and the CoT change? Which stiffness would you pick
#     for a flat floor, and which for rubble (see the paper's discussion)?
#
# (c) The printout counts the swings the obstacle reflex raised on a floor without obstacles (none at the paper's
#     setting). Lower its threshold ("controller.leg_params.obstacle_force_threshold_n", 10 N by default) until
#     it fires: how many watts do the raised swings cost? Look at weaver_sandbox/core/controllers/impedance.py:
#     at which swing_progress does it fire, and what tangential force does a foot that just lifted off still carry?
#     Propose a better detection rule (then try it in tutorial 07's plug-in).
