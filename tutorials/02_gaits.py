# %% [markdown]
# # Tutorial 02 -- gaits: how six legs take turns, and how a foot travels through one stride
#
# What you learn:
#   1. gait diagrams: when each leg is on the ground (stance) or in the air (swing) for the tripod
#      (duty factor 1/2), ripple (2/3) and wave (5/6) gaits, and how many feet carry the robot;
#   2. the duty factor beta = T_stance / T_stride and the phase offsets that define a gait;
#   3. the swing phase as a quintic Bezier curve: where its six control points sit, and why it leaves
#      and meets the ground moving exactly like a stance foot (continuous position and velocity);
#   4. stride length S = v * T_stance: at a fixed stride frequency the body speed is set by S, and the
#      small reach of Weaver's legs (max stride) caps the speed of each gait.
#
# As a script, from the repository root:
#
# ```
# Run:  python tutorials/02_gaits.py --out results/tutorial_02   (writes three PNGs)
# ```

# %%
import argparse
from pathlib import Path

from weaver_sandbox.viz.notebook import headless_unless_notebook, show, tutorial_args

headless_unless_notebook()  # a script draws into files (Agg); a notebook shows the figures inline
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from weaver_sandbox.core.gait import (  # noqa: E402
    GaitEngine,
    GaitParams,
    bezier,
    bezier_derivative,
    bezier_swing_control_points,
    nominal_feet_body,
    stance_velocity,
)
from weaver_sandbox.core.robot import WEAVER  # noqa: E402

OUT_DIR = "results/tutorial_02"
PATTERNS = ("tripod", "ripple", "wave")
LEG_LABELS = [f"{m.index} {m.name.replace('_', '-')}" for m in WEAVER.legs]
DT = 1.0 / 380.0  # a fine clock for smooth plots (the robot itself runs at 38 Hz)


# %%
def walk(pattern, seconds, command=(0.08, 0.0, 0.0), warmup_s=3.0, **gait):
    """Run a gait engine with a constant command; return the states after a warm-up (ramp done)."""
    engine = GaitEngine(GaitParams(pattern=pattern, **gait))
    engine.set_command(command)
    for _ in range(int(warmup_s / DT)):
        engine.step(DT)
    return engine, [engine.step(DT) for _ in range(int(seconds / DT))]


# %%
def fig_gait_diagrams(out):
    """1. Stance (black bars) and swing (gaps) of the six legs over two strides, per gait."""
    fig, axes = plt.subplots(len(PATTERNS), 1, figsize=(10, 8), sharex=True)
    for ax, pattern in zip(axes, PATTERNS, strict=True):
        engine, states = walk(pattern, 2.0 - DT)  # two strides at 1 Hz
        t = np.array([s.t_s for s in states]) - states[0].t_s
        stance = np.array([s.stance for s in states])
        for leg in range(6):
            # draw each contiguous stance interval as a horizontal bar
            on = np.flatnonzero(np.diff(np.r_[0, stance[:, leg].astype(int), 0]) != 0).reshape(-1, 2)
            ax.broken_barh([(t[a], t[b - 1] - t[a]) for a, b in on], (5 - leg - 0.35, 0.7), color="k")
        down = stance.sum(axis=1)
        ax.set_yticks(range(6), LEG_LABELS[::-1], fontsize=8)
        ax.set_title(f"{pattern}: duty factor beta = {engine.duty:.3f} (measured {stance.mean():.3f}), "
                     f"feet on the ground: {down.min()} to {down.max()}", fontsize=10)
    axes[-1].set_xlabel("time (s), stride frequency 1 Hz: black = stance, white = swing")
    fig.tight_layout()
    show(fig, out / "02_gait_diagrams.png")


# %%
def fig_bezier_swing(out):
    """2. One swing of the middle-left leg in the body frame: the curve, its control points, speed."""
    gp = GaitParams(pattern="tripod", step_height_m=0.04)
    twist = np.array([0.1, 0.0, 0.0])  # walking forward at 0.1 m/s
    t_st, t_sw = gp.stance_duration_s, gp.swing_duration_s
    nominal = nominal_feet_body()[1]
    half = np.array([0.5 * twist[0] * t_st, 0.0, 0.0])  # a stance foot moves back by S = v T_stance
    p_lo, p_td = nominal - half, nominal + half  # lift-off at the rear end, touchdown at the front end
    v_st = stance_velocity(np.stack([p_lo, p_td]), twist)  # the ground seen from the body: -v
    cp = bezier_swing_control_points(p_lo, v_st[0], p_td, v_st[1], t_sw, gp.step_height_m)
    u = np.linspace(0, 1, 201)
    cps = np.broadcast_to(cp, (u.size, 6, 3))
    curve = bezier(cps, u)
    speed = bezier_derivative(cps, u)[:, 0] / t_sw  # d/dt = d/du / T_swing

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.5), gridspec_kw={"width_ratios": [1.2, 1]})
    z0 = nominal[2]
    a1.plot([p_lo[0], p_td[0]], [z0, z0], "b-", lw=3, alpha=0.4, label="stance (foot on the ground)")
    a1.plot(curve[:, 0], curve[:, 2], "k-", label="swing: quintic Bezier")
    a1.plot(cp[:, 0], cp[:, 2], "o--", color="tab:orange", label="control points")
    for name, p in (("P0", cp[0]), ("P1", cp[1]), ("P2 = P3", cp[2]), ("P4", cp[4]), ("P5", cp[5])):
        a1.annotate(name, (p[0], p[2]), textcoords="offset points", xytext=(4, 4))
    a1.set(xlabel="x1 (m), forward", ylabel="z1 (m), up", aspect="equal",
           ylim=(z0 - 0.008, z0 + 1.8 * gp.step_height_m),
           title=f"S = v T_stance = {twist[0] * t_st * 100:.1f} cm, step height {gp.step_height_m * 100:.0f} cm")
    a1.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=3)
    before, after = np.array([-0.15, 0.0]), np.array([t_sw, t_sw + 0.15])
    a2.plot(before, [-twist[0]] * 2, "b-", lw=3, alpha=0.4, label="stance before / after: -v")
    a2.plot(after, [-twist[0]] * 2, "b-", lw=3, alpha=0.4)
    a2.plot(u * t_sw, speed, "k-", label="swing")
    a2.set(xlabel="time from lift-off (s)", ylabel="dx/dt of the foot in the body frame (m/s)",
           title="P1, P4: lift-off and touchdown at stance speed")
    a2.legend(fontsize=8, loc="center")
    fig.tight_layout()
    show(fig, out / "02_bezier_swing.png")


# %%
def fig_stride_vs_velocity(out):
    """3. Stride length against commanded speed at 1 Hz; each gait saturates at the max stride."""
    v = np.linspace(0, 0.2, 81)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for pattern in PATTERNS:
        engine = GaitEngine(GaitParams(pattern=pattern))
        stride = []
        for vx in v:
            engine.set_command((vx, 0.0, 0.0))  # the engine scales a too-fast command down
            stride.append(engine.stride_lengths(engine.target).max())
        v_max = engine.params.max_stride_length_m / engine.params.stance_duration_s
        ax.plot(v, np.array(stride) * 100, label=f"{pattern} (beta = {engine.duty:.2f}), v_max = {v_max:.3f} m/s")
    ax.axhline(GaitParams().max_stride_length_m * 100, color="grey", ls=":", label="max stride (leg reach)")
    ax.set(xlabel="commanded forward speed v (m/s)", ylabel="stride length S (cm)",
           title="S = v * beta / f, clamped: slower gaits (higher beta) are capped earlier")
    ax.legend(fontsize=8)
    fig.tight_layout()
    show(fig, out / "02_stride_vs_velocity.png")


# %% [markdown]
# ## Options
# A script takes them from its command line (`--out DIR`);
# a notebook has none and takes them from `ARGV` in the next cell (tagged `parameters`: papermill and the
# tests replace it), e.g. `ARGV = ["--out", "/tmp/figures"]`.

# %% tags=["parameters"]
ARGV: list[str] = []  # the notebook's command line; a script reads sys.argv instead

# %%
parser = argparse.ArgumentParser(description="Tutorial 02 -- gaits: how six legs take turns and how a foot travels")
parser.add_argument("--out", default=OUT_DIR, help="folder for the PNGs (default %(default)s)")
out = Path(tutorial_args(parser, ARGV).out)
out.mkdir(parents=True, exist_ok=True)

# %% [markdown]
# ## 1.-2. Gait diagrams and duty factors

# %%
fig_gait_diagrams(out)

# %% [markdown]
# ## 3. The quintic Bezier swing

# %%
fig_bezier_swing(out)

# %% [markdown]
# ## 4. Stride length against velocity

# %%
fig_stride_vs_velocity(out)
print(f"wrote 3 figures to {out}")

# %% [markdown]
# ## Exercise
#   a) Make a "tetrapod" gait: pattern="custom", duty_factor=2/3 and phase offsets so that the legs
#      lift in the pairs (1, 5), (3, 4), (2, 6). Add it to PATTERNS' diagrams: are there always four
#      feet on the ground? Is any pair of neighbouring legs in the air together?
#
#   b) In fig_bezier_swing, set the swing to start and end at zero velocity (use np.zeros(3) for the
#      stance velocities). Plot the foot speed: what happens at lift-off and touchdown, and why would
#      a real foot slip or stub its toe there?
#
#   c) Raise stride_frequency_hz to 1.5 in fig_stride_vs_velocity. Which gait now reaches 0.12 m/s,
#      the paper's flat-ground speed (table IV)?
