# %% [markdown]
# # Tutorial 01 -- kinematics of Weaver's 5-DoF leg
#
# What you learn:
#   1. forward kinematics (FK): joint angles -> foot position, with the DH frames of table I;
#   2. the Coxa frame 2 of each leg (z2 points DOWN, y2 outward) and how six legs sit on the body;
#   3. closed-form inverse kinematics (IK, eqs. 4-14): foot position + tarsus direction -> angles,
#      with its two solutions "tibia up" (knee above, the standing pose) and "tibia down";
#   4. where the leg can reach (a workspace slice) and what the joint limits cut away;
#   5. why the redundant joints matter: the tarsus stays aligned with gravity while the body tilts.
#
# As a script, from the repository root:
#
# ```
# Run:  python tutorials/01_kinematics.py --out results/tutorial_01   (writes five PNGs)
# ```

# %%
import argparse
from pathlib import Path

import matplotlib

from weaver_sandbox.viz.notebook import headless_unless_notebook, show, tutorial_args

headless_unless_notebook()  # a script draws into files (Agg); a notebook shows the figures inline
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from weaver_sandbox.core import kinematics as kin  # noqa: E402
from weaver_sandbox.core.robot import WEAVER  # noqa: E402

OUT_DIR = "results/tutorial_01"
LEG = WEAVER.leg  # link lengths of table III, metres


# %%
def draw_frames(ax, frames, scale=0.035):
    """Short red/green/blue arrows for the x/y/z axes of 4x4 frames (..., 4, 4)."""
    for h in frames.reshape(-1, 4, 4):
        for axis, colour in enumerate("rgb"):
            ax.quiver(*h[:3, 3], *(scale * h[:3, axis]), color=colour, linewidth=0.8)


# %%
def fig_one_leg(out):
    """1. FK of one leg in three poses, drawn in its Coxa frame with every DH frame."""
    poses = {"stretched q = 0": np.zeros(5),
             "nominal stance": kin.nominal_stance_q()[0],
             "coxa +0.5, coxa_t +0.3, lifted": np.array([0.5, 0.3, 1.3, -1.0, -1.2])}
    fig = plt.figure(figsize=(13, 4.8))
    for k, (title, q) in enumerate(poses.items()):
        ax = fig.add_subplot(1, 3, k + 1, projection="3d")
        pts = kin.joint_positions(q)  # o2 (coxa), o3, o4 (femur), o5 (tibia), o6 (tarsus), foot
        ax.plot(*pts.T, "k-o", markersize=3)
        draw_frames(ax, kin.joint_frames(q))
        ax.set(title=title, xlabel="x2", ylabel="y2 (out)", zlabel="z2 (down)",
               xlim=(-0.2, 0.2), ylim=(0, 0.4), zlim=(-0.1, 0.25))
        ax.set_box_aspect((0.4, 0.4, 0.35))  # equal scale on all axes
        ax.invert_zaxis()  # z2 points to the ground: show "down" downward
        ax.view_init(elev=20, azim=-35)
        ax.locator_params(nbins=4)
        foot = kin.forward_kinematics(q)
        ax.text(*foot, " foot ({:.3f}, {:.3f}, {:.3f}) m".format(*foot), fontsize=7)
    fig.suptitle("FK in the Coxa frame 2; arrows: x red, y green, z blue of frames 2, 3, 4, 5, 6, e")
    fig.tight_layout()
    show(fig, out / "01_one_leg_frames.png")


# %%
def leg_points_body(q6):
    """Joint positions of all six legs in the body frame 1: (6, 6, 3)."""
    return kin.transform_points(kin.body_from_coxa()[:, None], kin.joint_positions(q6))


# %%
def draw_body(ax, h_world_body=None):
    """The hexagon through the six coxa joints (in the body frame, or moved by a 4x4 transform)."""
    ring = kin.body_from_coxa()[[0, 3, 4, 5, 2, 1, 0], :3, 3]  # fl, fr, mr, rr, rl, ml, back to fl
    if h_world_body is not None:
        ring = kin.transform_points(h_world_body, ring)
    ax.plot(*ring.T, "-", color="tab:gray", linewidth=2)


# %%
def fig_six_legs(out):
    """2. All six legs on the body: the same joint angles look mirrored because the Coxa frames are."""
    q_stance = kin.nominal_stance_q()
    q_turn = q_stance.copy()
    q_turn[:, 0] = 0.4  # every coxa +0.4 rad (about z2, i.e. clockwise from above): left feet swing forward,
    # right feet backward -- the same angle means a different motion on each side
    stance, turn = leg_points_body(q_stance), leg_points_body(q_turn)  # (6 legs, 6 points, xyz)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"][:6]
    fig = plt.figure(figsize=(15, 4.6))
    grid = fig.add_gridspec(1, 3, width_ratios=(1.1, 1.0, 1.3))
    ax = fig.add_subplot(grid[0], projection="3d")
    draw_body(ax)
    for leg, pts, c in zip(WEAVER.legs, stance, colours, strict=True):
        ax.plot(*pts.T, "-o", color=c, markersize=2, label=f"{leg.index} {leg.name}")
    ax.quiver(0, 0, 0, 0.1, 0, 0, color="k")  # x1: forward
    ax.set(title="nominal stance (3D)", xlabel="x1 (fwd)", ylabel="y1 (left)", zlabel="z1 (up)",
           xlim=(-0.4, 0.4), ylim=(-0.4, 0.4), zlim=(-0.2, 0.1))
    ax.set_box_aspect((0.8, 0.8, 0.3))
    ax.view_init(elev=22, azim=-70)
    ax.locator_params(nbins=5)
    ax.legend(fontsize=7, loc="upper left")
    top = fig.add_subplot(grid[1])  # top view x1-y1
    rear = fig.add_subplot(grid[2])  # view from behind, y1-z1
    for pts_s, pts_t, c in zip(stance, turn, colours, strict=True):
        top.plot(pts_s[:, 0], pts_s[:, 1], "-o", color=c, markersize=2)
        top.plot(pts_t[:, 0], pts_t[:, 1], "--", color=c)
        rear.plot(pts_s[:, 1], pts_s[:, 2], "-o", color=c, markersize=2)
    ring = kin.body_from_coxa()[[0, 3, 4, 5, 2, 1, 0], :3, 3]
    top.plot(ring[:, 0], ring[:, 1], color="tab:gray", linewidth=2)
    top.annotate("", (0.12, 0), (0, 0), arrowprops={"arrowstyle": "->"})
    top.set(title="top view: solid stance, dashed all q1 = +0.4 rad", xlabel="x1 (fwd) [m]", ylabel="y1 [m]",
            aspect="equal")
    rear.axhline(-WEAVER.nominal_body_height_m, color="tab:brown", linewidth=1)
    rear.set(title="from behind: tarsi vertical, feet on the ground", xlabel="y1 (left) [m]",
             ylabel="z1 (up) [m]", aspect="equal")
    rear.invert_xaxis()  # from behind, left is on the left
    fig.tight_layout()
    show(fig, out / "02_six_legs.png")


# %%
def fig_tibia_up_down(out):
    """3. IK has two solutions for the knee; only "tibia up" respects the joint limits when standing."""
    target, down = np.array(WEAVER.nominal_foot_coxa_m), np.array([0.0, 0.0, 1.0])
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for tibia, colour in ((kin.TIBIA_UP, "tab:blue"), (kin.TIBIA_DOWN, "tab:red")):
        res = kin.inverse_kinematics_direction(target, down, tibia=tibia)
        pts = kin.joint_positions(res.q_rad)
        ax.plot(pts[:, 1], pts[:, 2], "-o", color=colour,
                label=f"tibia {tibia}: q4 = {np.degrees(res.q_rad[3]):.0f}, q5 = {np.degrees(res.q_rad[4]):.0f} deg, "
                      f"within limits: {res.within_limits}")
    ax.plot(*target[1:], "k*", markersize=12, label="foot target (tarsus vertical)")
    ax.set(xlabel="y2 (outward) [m]", ylabel="z2 (down) [m]", aspect="equal",
           title="Same foot, same tarsus direction, two knees (side view, x2 = 0)", ylim=(0.2, -0.04))
    ax.axhline(WEAVER.nominal_body_height_m, color="tab:brown", linewidth=1)  # the ground
    ax.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    show(fig, out / "03_tibia_up_down.png")


# %%
def fig_workspace(out):
    """4. Which foot positions in the plane x2 = 0 can be reached with a given tarsus direction?"""
    y, z = np.meshgrid(np.linspace(0.0, 0.42, 211), np.linspace(-0.15, 0.35, 251))
    p = np.stack([np.zeros_like(y), y, z], axis=-1)  # (251, 211, 3): the IK is vectorised
    leg = WEAVER.legs[1]  # middle left
    fig, axes = plt.subplots(1, 3, figsize=(12, 4.2), sharey=True)
    for ax, beta_deg in zip(axes, (-20, 0, 20), strict=True):
        res = kin.inverse_kinematics(p, 0.0, np.radians(beta_deg), leg, tibia=kin.TIBIA_UP)
        code = np.where(res.ok, 2, np.where(res.reachable, 1, 0))  # 2 ok, 1 only outside the limits, 0 unreachable
        ax.pcolormesh(y, z, code, cmap=matplotlib.colors.ListedColormap(["white", "orange", "tab:green"]),
                      vmin=0, vmax=2, shading="auto")
        ax.plot(*WEAVER.nominal_foot_coxa_m[1:], "k*", markersize=10)
        ax.set(title=f"delta = 0, beta = {beta_deg:+d} deg", xlabel="y2 (outward) [m]", aspect="equal")
    axes[0].set_ylabel("z2 (down) [m]")
    axes[0].invert_yaxis()
    fig.suptitle("Workspace slice x2 = 0, tibia up. Green: reachable within the joint limits; orange: reachable only\n"
                 "outside them; white: unreachable. Star: nominal foot. beta > 0 tilts the foot inward, pushing "
                 "the tarsus joint outward.")
    fig.tight_layout()
    show(fig, out / "04_workspace_slice.png")


# %%
def fig_tilted_body(out):
    """5. Feet stay on flat ground while the body rolls and pitches; IK keeps every tarsus vertical."""
    h0 = kin.world_from_body([0.0, 0.0, WEAVER.nominal_body_height_m], 0.0, 0.0, 0.0)
    feet_world = kin.transform_points(h0, kin.feet_in_body(kin.nominal_stance_q()))  # on the ground z0 = 0
    # (roll, pitch) in deg and the world axis we look along: roll > 0 lifts the left side, pitch > 0 the tail
    cases = [(0, 0, "x"), (12, 0, "x"), (-12, 0, "x"), (0, 12, "y"), (0, -12, "y"), (10, 10, "x")]
    fig, axes = plt.subplots(2, 3, figsize=(13, 6.5), sharey=True)
    for ax, (roll_deg, pitch_deg, along) in zip(axes.flat, cases, strict=True):
        roll, pitch = np.radians(roll_deg), np.radians(pitch_deg)
        h = kin.world_from_body([0.0, 0.0, WEAVER.nominal_body_height_m], roll, pitch, 0.0)
        feet_coxa = kin.coxa_from_body_points(kin.transform_points(np.linalg.inv(h), feet_world))  # world->body->coxa
        g2 = kin.gravity_direction_coxa(roll, pitch)  # gravity in each Coxa frame = the wanted tarsus direction
        res = kin.inverse_kinematics_direction(feet_coxa, g2)  # six legs in one call
        d = kin.tarsus_direction(res.q_rad)
        tilt = np.degrees(np.arctan2(np.linalg.norm(np.cross(d, g2), axis=-1), np.sum(d * g2, axis=-1)))
        horizontal = 1 if along == "x" else 0  # seen from behind: y0 across; from the right side: x0 across
        for pts in kin.transform_points(h, leg_points_body(res.q_rad)):
            ax.plot(pts[:, horizontal], pts[:, 2], "-", color="tab:blue", linewidth=1)
            ax.plot(pts[4:, horizontal], pts[4:, 2], "-", color="tab:red", linewidth=3)  # tarsus o6 -> foot
        ring = kin.transform_points(h, kin.body_from_coxa()[:, :3, 3])
        ax.plot(ring[[1, 4], horizontal] if along == "x" else ring[[0, 2], horizontal],
                ring[[1, 4], 2] if along == "x" else ring[[0, 2], 2], color="tab:gray", linewidth=4)  # body
        ax.axhline(0.0, color="tab:brown")
        ax.set(title=f"roll {roll_deg}, pitch {pitch_deg} deg: ok = {bool(res.ok.all())}\n"
                     f"max tarsus angle to gravity {tilt.max():.0e} deg", aspect="equal", xlim=(-0.45, 0.45),
               xlabel="y0 (seen from behind) [m]" if along == "x" else "x0 (seen from the right) [m]")
        if along == "x":
            ax.invert_xaxis()  # from behind, the robot's left is on the left
    axes[0, 0].set_ylabel("z0 (up) [m]")
    axes[1, 0].set_ylabel("z0 (up) [m]")
    fig.suptitle("Body tilts, feet fixed on flat ground: IK with gravity per leg keeps every tarsus (red) vertical")
    fig.tight_layout()
    show(fig, out / "05_tarsus_vertical_tilted_body.png", dpi=100)


# %%
def check_ik_round_trip(n=20000, seed=0):
    """IK then FK over random targets: how close do we get? (Prints the worst error.)"""
    rng = np.random.default_rng(seed)
    p = rng.uniform([-0.15, 0.05, 0.0], [0.15, 0.35, 0.3], size=(n, 3))
    delta, beta = rng.uniform(-np.radians(30), np.radians(30), size=(2, n))
    res = kin.inverse_kinematics(p, delta, beta, WEAVER.legs[0])
    err = np.linalg.norm(kin.forward_kinematics(res.q_rad[res.reachable]) - p[res.reachable], axis=-1)
    print(f"IK->FK: {res.reachable.mean():.0%} of {n} random targets reachable, worst error {err.max():.1e} m")


# %% [markdown]
# ## Options
# A script takes them from its command line (`--out DIR`);
# a notebook has none and takes them from `ARGV` in the next cell (tagged `parameters`: papermill and the
# tests replace it), e.g. `ARGV = ["--out", "/tmp/figures"]`.

# %% tags=["parameters"]
ARGV: list[str] = []  # the notebook's command line; a script reads sys.argv instead

# %%
parser = argparse.ArgumentParser(description="Tutorial 01 -- kinematics of Weaver's 5-DoF leg")
parser.add_argument("--out", default=OUT_DIR, help="folder for the PNGs (default %(default)s)")
out = Path(tutorial_args(parser, ARGV).out)
out.mkdir(parents=True, exist_ok=True)

# %% [markdown]
# ## 1. Forward kinematics of one leg, with every DH frame

# %%
fig_one_leg(out)

# %% [markdown]
# ## 2. The six Coxa frames on the body: the same joint angles look mirrored

# %%
fig_six_legs(out)

# %% [markdown]
# ## 3. Closed-form IK: two knees, "tibia up" and "tibia down"

# %%
fig_tibia_up_down(out)

# %% [markdown]
# ## 4. Where the leg can reach: a workspace slice

# %%
fig_workspace(out)

# %% [markdown]
# ## 5. The tarsi stay vertical while the body tilts; IK then FK round trip

# %%
fig_tilted_body(out)
check_ik_round_trip()
print(f"wrote {len(list(out.glob('*.png')))} PNGs to {out}")

# %% [markdown]
# ## Exercise
# a) Pitch the body nose-down by 20 deg in fig_tilted_body. Which legs leave their workspace first
#    (res.ok is False), and is it reach (res.reachable) or a joint limit? Move the feet 3 cm inward
#    (smaller y2) and try again.
#
# b) Using kin.direction_to_control_angles, print (delta, beta) of all six legs for roll 10 deg.
#    Why do the left and the right legs get opposite signs, and why do front, middle and rear agree?
#
# c) Finite differences: check one column of kin.jacobian(q) against (FK(q + h e_k) - FK(q - h e_k)) / 2h.
