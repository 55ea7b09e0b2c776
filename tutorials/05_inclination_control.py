# %% [markdown]
# # Tutorial 05 -- inclination control (section III-A, eqs. 15-19) on slopes of any heading
#
# What you learn:
#   1. how to put the robot on a slope that rises ahead of it, to its left or behind it (scenario key
#      terrain.heading_deg, relative to the robot's start heading) -- and why the paper needs both control
#      angles delta_d and beta_d for that (LAURON V's single angle handles only the first case);
#   2. tarsus alignment: the angle between each tarsus link and world vertical, computed from the recorded
#      joint angles (forward kinematics) and the body attitude; without inclination control the tarsus is
#      fixed to the body and tilts with it, with it the tarsus stays vertical (eq. 19 + the IK of II-B);
#   3. body pose shift, eq. 16: the body turns back toward level by k_1 = 0.35 of the slope, so its attitude is
#      (1 - k_1) times the slope's; eq. 17: its centre moves uphill toward the vertical above the feet;
#   4. comparing measured time series with the equations' predictions, number by number.
#
# As a script, from the repository root:
#
# ```
# Run:  python tutorials/05_inclination_control.py --out results/tutorial_05   (four PNGs)
#       add --quick for a first look: every step, shorter runs (what the tests run; the numbers then mean little)
# The same run from a shell, e.g. slope rising to the left, inclination off:
#       weaver run incline_static --controller position --no-inclination --set terrain.angle_deg=15 \
#           --set terrain.heading_deg=90 --set command.forward_mps=0.05 --duration 8
# ```

# %%
import argparse
import math
from dataclasses import dataclass
from pathlib import Path

from weaver_sandbox.viz.notebook import headless_unless_notebook, show, tutorial_args

headless_unless_notebook()  # a script draws into files (Agg); a notebook shows the figures inline
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from weaver_sandbox.config.scenario import load_scenario  # noqa: E402
from weaver_sandbox.core import kinematics as kin  # noqa: E402
from weaver_sandbox.core.controllers.inclination import InclinationParams  # noqa: E402
from weaver_sandbox.core.robot import WEAVER  # noqa: E402
from weaver_sandbox.sim.terrain import make_terrain  # noqa: E402
from weaver_sandbox.studies.runner import random_streams, run_scenario  # noqa: E402

OUT_DIR = "results/tutorial_05"
SLOPE_DEG = 15.0
HEADINGS_DEG = (0, 90, 180)  # slope rises ahead of the robot, to its left, behind it (it walks downhill)
HEADING_NAMES = {0: "rising ahead (walk uphill)", 90: "rising to the left (walk across)",
                 180: "rising behind (walk downhill)"}
K = InclinationParams()  # the paper's gains: k_p1 = k_r1 = 0.35, k_p2 = k_r2 = 0.75
H = WEAVER.nominal_body_height_m  # z_body of eq. 17
STYLE = {False: dict(color="tab:red", label="inclination off"), True: dict(color="tab:green", label="inclination on")}


# %%
@dataclass(frozen=True)
class Scope:
    """How much the tutorial simulates, in s of simulated time: the length of each of the six runs and the time
    after which the numbers are judged. FULL is the tutorial; QUICK (--quick) runs every step with half-length runs."""

    duration_s: float = 8.0
    settled_s: float = 4.0  # the inclination estimate is low-passed (0.5 s) and rate limited: judge after this time

    @property
    def pick_s(self) -> float:
        """s: the instant the legs are drawn at, half-way through the settled part."""
        return self.settled_s + 0.5 * (self.duration_s - self.settled_s)


FULL = Scope()
QUICK = Scope(duration_s=4.0, settled_s=3.0)  # judged over the last second, legs drawn at 3.5 s


# %%
def scenario(heading_deg, inclination, scope):
    """1. The built-in incline_static scenario, edited by overrides: every foot starts on the incline
    (run_up_m < 0 puts the start 1.5 m up the slope), the robot walks slowly forward at 5 cm/s. The leg
    controller is plain position control in both cases, so only the posture plug-in differs."""
    return load_scenario("incline_static", [
        f"terrain.angle_deg={SLOPE_DEG}", f"terrain.heading_deg={heading_deg}", "terrain.width_m=4",
        "terrain.run_up_m=-1.5", "controller.leg=position", f"controller.inclination={str(inclination).lower()}",
        "command.forward_mps=0.05", f"duration_s={scope.duration_s}"])


# %%
def tarsus_angle_to_vertical_deg(series):
    """2. (N, 6) angle between each tarsus (tarsus joint -> foot) and world down, deg.

    Coxa frame 2 --R_1^2--> body frame 1 --R_0^1(roll, pitch, yaw)--> world frame 0, all from recorded data."""
    d2 = kin.tarsus_direction(series["q_rad"])  # (N, 6, 3) unit vectors in each Coxa frame, from FK
    d1 = np.einsum("lij,nlj->nli", kin.body_from_coxa()[:, :3, :3], d2)  # rotate into the body frame
    rpy = series["body_rpy_rad"]
    d0 = np.einsum("nij,nlj->nli", kin.rotation_rpy(rpy[:, 0], rpy[:, 1], rpy[:, 2]), d1)  # into the world
    return np.degrees(np.arccos(np.clip(-d0[..., 2], -1.0, 1.0)))  # angle to (0, 0, -1)


# %%
def slope_attitude_deg(heading_deg):
    """3. Roll and pitch (deg) of a body lying flat on the slope, facing x0: its z1 axis is the ground normal
    n = (-sin a cos h, -sin a sin h, cos a); with R = Ry(pitch) Rx(roll): roll = asin(sin a sin h),
    pitch = -atan(tan a cos h) (nose up is negative pitch: z1 x x1 convention of robot.py)."""
    a, h = math.radians(SLOPE_DEG), math.radians(heading_deg)
    return math.degrees(math.asin(math.sin(a) * math.sin(h))), -math.degrees(math.atan(math.tan(a) * math.cos(h)))


# %%
def uphill_offset_m(series, heading_deg):
    """3. Horizontal offset (m) of the body centre from the centroid of the six feet, along the uphill direction."""
    up = np.array([math.cos(math.radians(heading_deg)), math.sin(math.radians(heading_deg))])
    centroid = series["foot_world_m"][..., :2].mean(axis=1)
    return (series["body_pos_m"][:, :2] - centroid) @ up


# %%
def fig_tarsus(runs, out):
    """2. The tarsus angle to vertical over time, mean and spread over the six legs."""
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2), sharey=True)
    for ax, hd in zip(axes, HEADINGS_DEG, strict=True):
        for inc in (False, True):
            s = runs[hd, inc].series
            ang = tarsus_angle_to_vertical_deg(s)
            ax.plot(s["t_s"], ang.mean(axis=1), **STYLE[inc])
            ax.fill_between(s["t_s"], ang.min(axis=1), ang.max(axis=1), color=STYLE[inc]["color"], alpha=0.2, lw=0)
        ax.axhline(SLOPE_DEG, color="0.4", ls="--", lw=1)
        ax.text(0.2, SLOPE_DEG + 0.5, f"slope {SLOPE_DEG:g} deg", fontsize=8, color="0.3")
        ax.set(title=f"heading {hd} deg: {HEADING_NAMES[hd]}", xlabel="time (s)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("tarsus angle to world vertical (deg)")
    axes[0].legend(fontsize=8, loc="center right")
    fig.suptitle(f"Tarsus alignment on a {SLOPE_DEG:g} deg slope: line = mean of six legs, band = min..max")
    fig.tight_layout()
    show(fig, out / "05_tarsus_alignment.png")


# %%
def fig_body_pose(runs, out):
    """3. Body roll and pitch over time against eq. 16's prediction (dotted)."""
    fig, axes = plt.subplots(2, 3, figsize=(14, 6.5), sharex=True, sharey=True)
    for col, hd in enumerate(HEADINGS_DEG):
        ground = slope_attitude_deg(hd)
        for inc in (False, True):
            s = runs[hd, inc].series
            for row in (0, 1):  # roll, pitch
                ax = axes[row, col]
                ax.plot(s["t_s"], np.degrees(s["body_rpy_rad"][:, row]), lw=1, **STYLE[inc])
                k1 = (K.k_r1, K.k_p1)[row] if inc else 0.0
                ax.axhline((1 - k1) * ground[row], color=STYLE[inc]["color"], ls=":", lw=1.5)
        axes[0, col].set_title(f"heading {hd} deg: {HEADING_NAMES[hd]}", fontsize=10)
        axes[1, col].set_xlabel("time (s)")
    axes[0, 0].set_ylabel("body roll (deg)")
    axes[1, 0].set_ylabel("body pitch (deg)")
    for ax in axes.flat:
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(f"Body attitude on a {SLOPE_DEG:g} deg slope. Dotted: prediction -- off: the body lies parallel to "
                 f"the ground; on (eq. 16): (1 - k_1) x the slope, k_1 = {K.k_p1:g}")
    fig.tight_layout()
    show(fig, out / "05_body_pose.png")


# %%
def fig_body_shift(runs, out, settled_s):
    """3. Eq. 17: the body centre moves uphill toward the vertical through the feet."""
    a = math.radians(SLOPE_DEG)
    # Body centre at height h along a direction tilted from the ground normal toward vertical by k_2 * slope:
    predicted = {False: -H * math.sin(a), True: -H * math.sin((1 - K.k_p2) * a)}
    fig, ax = plt.subplots(figsize=(8, 4.5))
    width = 0.35
    for i, inc in enumerate((False, True)):
        measured = [100 * uphill_offset_m(runs[hd, inc].series, hd)[runs[hd, inc].series["t_s"] > settled_s].mean()
                    for hd in HEADINGS_DEG]
        x = np.arange(len(HEADINGS_DEG)) + (i - 0.5) * width
        ax.bar(x, measured, width, color=STYLE[inc]["color"], alpha=0.7, label=f"{STYLE[inc]['label']}: measured")
        ax.hlines(100 * predicted[inc], x[0] - width / 2, x[-1] + width / 2, color=STYLE[inc]["color"], ls="--",
                  label=f"{STYLE[inc]['label']}: eq. 17 ({100 * predicted[inc]:.1f} cm)")
    ax.set_xticks(np.arange(len(HEADINGS_DEG)), [f"heading {hd} deg" for hd in HEADINGS_DEG])
    ax.axhline(0, color="k", lw=0.6)
    ax.set_ylabel("body centre - feet centroid, uphill (cm)")
    ax.set_title(f"Body shift on a {SLOPE_DEG:g} deg slope (mean after {settled_s:g} s); "
                 "negative = downhill of the feet", fontsize=10)
    ax.legend(fontsize=8, loc="lower right")
    ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    show(fig, out / "05_body_shift.png")


# %%
def fig_legs(runs, out, t_pick_s):
    """2. Like the paper's fig. 8: the legs drawn in the world at one instant, side view (slope ahead)
    and rear view (slope to the left), inclination off and on."""
    fig, axes = plt.subplots(2, 2, figsize=(12, 7.5))
    for row, (hd, axis_idx, axis_name) in enumerate(((0, 0, "x0 forward"), (90, 1, "y0 left"))):
        for col, inc in enumerate((False, True)):
            r = runs[hd, inc]
            s = r.series
            i = int(np.searchsorted(s["t_s"], t_pick_s))
            pose = kin.world_from_body(s["body_pos_m"][i], *s["body_rpy_rad"][i])
            joints_body = kin.transform_points(kin.body_from_coxa()[:, None], kin.joint_positions(s["q_rad"][i]))
            joints = kin.transform_points(pose, joints_body)  # (6 legs, 6 points, 3) in the world
            ax = axes[row, col]
            # The same terrain the run used: same seed, same random stream (runner.random_streams).
            terrain = make_terrain(r.scenario.terrain, random_streams(r.scenario.seed)["terrain"], r.scenario.start)
            u = np.linspace(-0.4, 0.4, 50) + s["body_pos_m"][i, axis_idx]
            xy = [u, np.full_like(u, s["body_pos_m"][i, 1])] if axis_idx == 0 else [
                np.full_like(u, s["body_pos_m"][i, 0]), u]
            ax.fill_between(u, terrain.height_at(*xy), -0.5, color="0.85")
            ring = joints[[0, 3, 4, 5, 2, 1, 0], 0]  # the body: hexagon through the six coxa joints
            ax.plot(ring[:, axis_idx], ring[:, 2], color="tab:blue", lw=4, alpha=0.5, solid_capstyle="round")
            near = [0, 1, 2] if axis_idx == 0 else [0, 3]  # left legs seen from the right side; front legs from behind
            for leg in range(6):
                style = dict(color="k", lw=2) if leg in near else dict(color="0.6", lw=1)
                ax.plot(joints[leg, :, axis_idx], joints[leg, :, 2], "-o", ms=2.5, **style)
                ax.plot(joints[leg, 4:, axis_idx], joints[leg, 4:, 2], color=STYLE[inc]["color"], lw=3)  # tarsus
            ang = tarsus_angle_to_vertical_deg(s)[i]
            ax.set_title(f"slope {HEADING_NAMES[hd].split(' (')[0]}, {STYLE[inc]['label']}: "
                         f"tarsus {ang.min():.1f}..{ang.max():.1f} deg from vertical", fontsize=10)
            ax.set_aspect("equal")
            ax.set(xlim=(u[0], u[-1]), ylim=(joints[..., 2].min() - 0.08, joints[..., 2].max() + 0.05),
                   xlabel=f"{axis_name} (m)", ylabel="z0 up (m)")
            if axis_idx == 1:
                ax.invert_xaxis()  # seen from behind the robot: its left on the left of the picture
            ax.grid(alpha=0.3)
    fig.suptitle(f"Legs in the world at t = {t_pick_s:g} s, like the paper's fig. 8 (blue: body, coloured: tarsus "
                 "links, black: near legs, grey: far legs)")
    fig.tight_layout()
    show(fig, out / "05_legs_on_slope.png")


# %% [markdown]
# ## Options
# A script takes them from its command line (`--out DIR`, `--quick`);
# a notebook has none and takes them from `ARGV` in the next cell (tagged `parameters`: papermill and the
# tests replace it), e.g. `ARGV = ["--quick"]`.

# %% tags=["parameters"]
ARGV: list[str] = []  # the notebook's command line; a script reads sys.argv instead

# %%
parser = argparse.ArgumentParser(description="Tutorial 05 -- inclination control on slopes of any heading")
parser.add_argument("--out", default=OUT_DIR, help="folder for the PNGs")
parser.add_argument("--quick", action="store_true",
                    help="every step with half-length runs, in a little over half the time (what the test suite "
                         "runs); the numbers then mean little")
args = tutorial_args(parser, ARGV)
scope = QUICK if args.quick else FULL
out = Path(args.out)
out.mkdir(parents=True, exist_ok=True)

# %% [markdown]
# ## 1. Three slope headings, inclination control off and on

# %%
runs = {}
for hd in HEADINGS_DEG:
    for inc in (False, True):
        runs[hd, inc] = run_scenario(scenario(hd, inc, scope))
        print(f"heading {hd:3d} deg, inclination {'on ' if inc else 'off'}: {runs[hd, inc].status}, "
              f"{runs[hd, inc].wall_time_s:.1f} s wall")

# %% [markdown]
# ## 2.-3. The numbers: measured (mean after `scope.settled_s`) against the predictions

# %%
print(f"\n{'heading':>8s} {'incl.':>5s} {'tarsus (deg)':>13s} {'roll meas/pred':>15s} {'pitch meas/pred':>16s} "
      f"{'shift cm':>9s} {'power W':>8s} {'CoT':>6s}")
for (hd, inc), r in runs.items():
    s = r.series
    late = s["t_s"] > scope.settled_s
    roll, pitch = np.degrees(s["body_rpy_rad"][late, :2]).mean(axis=0)
    g_roll, g_pitch = slope_attitude_deg(hd)
    k_r, k_p = (K.k_r1, K.k_p1) if inc else (0.0, 0.0)
    print(f"{hd:8d} {'on' if inc else 'off':>5s} {tarsus_angle_to_vertical_deg(s)[late].mean():13.1f} "
          f"{roll:7.1f}/{(1 - k_r) * g_roll:<7.1f} {pitch:8.1f}/{(1 - k_p) * g_pitch:<7.1f} "
          f"{100 * uphill_offset_m(s, hd)[late].mean():9.1f} {r.metrics['mean_power_w']:8.1f} "
          f"{float(r.metrics['cot']):6.1f}")
print(f"(CoT over {scope.duration_s:g} s at 5 cm/s is high and, walking across or downhill, not the paper's "
      "uphill case: tutorial 06 does table V.)")

# %% [markdown]
# ## 4. The figures: tarsus alignment, body pose against eq. 16, body shift against eq. 17, the legs on the slope

# %%
fig_tarsus(runs, out)

# %%
fig_body_pose(runs, out)

# %%
fig_body_shift(runs, out, scope.settled_s)

# %%
fig_legs(runs, out, scope.pick_s)
print(f"wrote {sorted(p.name for p in out.glob('05_*.png'))} to {out}")

# %% [markdown]
# ## Exercise
# (a) Put the slope on the diagonal (heading 45 deg). Now both roll and pitch change: are the two parts still
#     (1 - k_1) times the slope's roll and pitch? Which rotation does the plug-in use for a diagonal slope,
#     and why not the paper's product Rot_y Rot_x (read weaver_sandbox/core/controllers/inclination.py)?
#
# (b) Set the gains to their extremes with "controller.inclination_params.k_p1=1.0" (and k_r1): the body levels
#     completely. Which joint limits or workspace edges does that hit at 15 deg, and at 25 deg? Why does the
#     paper keep k_1 = 0.35 "to keep the leg inside of its workspace"?
#
# (c) Raise SLOPE_DEG step by step with inclination off and on, walking uphill. Where does each fail
#     (status, slip, torque limits in result.metrics)? Compare with the paper: 20 deg without, 30 deg with.
