# %% [markdown]
# # Tutorial 08 -- your own terrain: write a scenario file, validate it, run it, look at it
#
# What you learn:
#   1. a scenario file needs only the keys you want to change (tutorials/my_terrain.yaml: a rolling
#      meadow made of a heightfield); load_scenario() fills in every default and to_yaml() shows the
#      resolved file -- the exact record of what ran;
#   2. validation: a broken file never starts a simulation; it fails in milliseconds with ONE line naming
#      the file, the dotted key and the problem (a typo gets a "did you mean"); the CLI turns the same
#      message into exit code 2;
#   3. running your file and reading the terrain back: the same seed rebuilds the same random meadow
#      (runner.random_streams + sim.terrain.make_terrain), so you can plot the ground under the robot;
#   4. what the robot felt: body attitude, foot touchdown heights against the true ground, and the
#      proprioceptive roughness R_a along the path;
#   5. a terrain type the sandbox does not have, in ONE file: tutorials/my_stairs.py holds its config
#      class (the keys and limits of its scenario section) and its builder; tutorials/my_stairs.yaml
#      selects it with ``type: my_stairs.py:Stairs``; the robot climbs it.
#
# As a script, from the repository root:
#
# ```
# Run:  python tutorials/08_your_own_terrain.py --out results/tutorial_08   (three PNGs)
# From a shell:  python -m weaver_sandbox run tutorials/my_terrain.yaml --out results/run/my_meadow
#                python -m weaver_sandbox compare tutorials/my_stairs.yaml --runs 2 --workers 2 --out results/stairs
# ```

# %%
import argparse
from pathlib import Path

from weaver_sandbox.viz.notebook import headless_unless_notebook, show, tutorial_args

headless_unless_notebook()  # a script draws into files (Agg); a notebook shows the figures inline
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import yaml  # noqa: E402
from click.testing import CliRunner  # noqa: E402

from weaver_sandbox.cli import main as weaver_cli  # noqa: E402
from weaver_sandbox.config.scenario import ScenarioError, load_scenario, validate_scenario  # noqa: E402
from weaver_sandbox.core import metrics as mt  # noqa: E402
from weaver_sandbox.sim.terrain import make_terrain  # noqa: E402
from weaver_sandbox.studies.runner import random_streams, run_scenario  # noqa: E402

OUT_DIR = "results/tutorial_08"
HERE = Path(__file__).resolve().parent if "__file__" in globals() else Path.cwd()  # a notebook runs in its folder
MY_FILE = HERE / "my_terrain.yaml"
STAIRS_FILE = HERE / "my_stairs.yaml"


# %%
def show_validation(out):
    """2. Three deliberately broken copies of the file, each with its one-line error."""
    good = yaml.safe_load(MY_FILE.read_text())

    def broken(edit, what):
        data = yaml.safe_load(MY_FILE.read_text())  # a fresh copy to break
        edit(data)
        try:
            validate_scenario(data, file=f"{MY_FILE.name} ({what})")
        except ScenarioError as exc:
            print(f"  {exc}")  # one line: file: key: problem
            return exc
        raise AssertionError("this copy should not validate")

    print("broken copies:")
    broken(lambda d: d["terrain"].update(amplitude=d["terrain"].pop("amplitude_m")), "typo in a key")
    broken(lambda d: d["terrain"].update(amplitude_m=0.8), "out of range")
    broken(lambda d: d["terrain"].update(length_m=20.0, width_m=20.0, cell_size_m=0.02), "grid too big")
    exc = broken(lambda d: d.update(controller={"leg": "impedance", "inclination": "yes"}), "wrong type")
    print(f"  the exception also carries the parts: key={exc.key!r}, problem={exc.problem!r}")

    # The command line gives the same message and exit code 2 -- no traceback, no simulation started.
    bad_file = out / "my_terrain_broken.yaml"
    good["terrain"]["amplitude_m"] = 0.8
    bad_file.write_text(yaml.safe_dump(good, sort_keys=False))
    result = CliRunner().invoke(weaver_cli, ["run", str(bad_file), "--out", str(out / "never_written")])
    print(f"  weaver run {bad_file.name}: exit code {result.exit_code}, says: {result.output.strip().splitlines()[-1]}")
    # (the same check happens for overrides: load_scenario(MY_FILE, ["terrain.amplitude_m=0.8"]) fails alike)


# %%
def fig_terrain(sc, series, out):
    """3. The meadow from above with the robot's path and footholds, and a side profile along the path."""
    # The same random stream the run used builds the same layout, without PyBullet.
    terrain = make_terrain(sc.terrain, random_streams(sc.seed)["terrain"], start=sc.start)
    t = sc.terrain
    x = np.linspace(min(t.start_x_m, series["foot_world_m"][..., 0].min()) - 0.1, t.start_x_m + t.length_m + 0.1, 240)
    y = np.linspace(-t.width_m / 2 - 0.1, t.width_m / 2 + 0.1, 180)
    gx, gy = np.meshgrid(x, y)
    h = terrain.height_at(gx, gy)
    feet, contact = series["foot_world_m"], series["contact"]
    # a touchdown: the first tick of each contact episode
    leg, first, _ = mt.contact_episodes(contact)
    td = feet[first, leg]

    fig, (ax_map, ax_side) = plt.subplots(2, 1, figsize=(12, 9), height_ratios=(1.4, 1))
    im = ax_map.pcolormesh(gx, gy, 100 * h, cmap="YlOrBr", shading="auto", vmin=0, vmax=100 * t.amplitude_m)
    fig.colorbar(im, ax=ax_map, label="ground height (cm)")
    ax_map.plot(series["body_pos_m"][:, 0], series["body_pos_m"][:, 1], "k-", lw=2, label="body centre")
    ax_map.scatter(td[:, 0], td[:, 1], s=12, c=np.where(np.isin(leg, (0, 1, 2)), "tab:red", "tab:blue"),
                   edgecolors="k", linewidths=0.3, label="touchdowns (red left legs, blue right legs)")
    ax_map.set(xlabel="x0 (m)", ylabel="y0 (m)", title=f"{sc.name}: heightfield from above (seed {sc.seed})")
    ax_map.set_aspect("equal")
    ax_map.legend(fontsize=8, loc="upper left")

    # Side view: footholds of the left legs against the ground under them.
    for li, color in ((0, "tab:red"), (1, "tab:orange"), (2, "tab:brown")):
        sel = leg == li
        ground = terrain.height_at(td[sel, 0], td[sel, 1])
        ax_side.plot(td[sel, 0], 100 * ground, "_", color="k", ms=12, mew=2)
        ax_side.plot(td[sel, 0], 100 * td[sel, 2], "o", color=color, ms=5, mfc="none", label=f"leg {li + 1} touchdown")
    ax_side.plot([], [], "_", color="k", ms=12, mew=2, label="true ground under it")
    body_ground = terrain.height_at(series["body_pos_m"][:, 0], series["body_pos_m"][:, 1])
    ax_side.plot(series["body_pos_m"][:, 0], 100 * body_ground, color="0.5", lw=1, label="ground under the body")
    ax_side.plot(series["body_pos_m"][:, 0], 100 * (series["body_pos_m"][:, 2] - 0.15), "k--", lw=1,
                 label="body height - 15 cm (nominal height)")
    ax_side.set(xlabel="x0 (m)", ylabel="height (cm)",
                title="Side view: the left legs' footholds land on the true ground; the body rides over the bumps")
    ax_side.grid(alpha=0.3)
    ax_side.legend(fontsize=8, ncol=3)
    fig.tight_layout()
    show(fig, out / "08_terrain_and_path.png")


# %%
def fig_felt(sc, series, out):
    """4. What the robot felt on its way: attitude (truth and IMU) and R_a along x."""
    x = series["body_pos_m"][:, 0]
    ra = mt.roughness_ra_m(series["foot_body_fk_m"], series["contact"], series["imu_roll_rad"],
                           series["imu_pitch_rad"])
    edges = np.arange(x.min(), x.max() + 0.1, 0.1)
    fig, (ax_a, ax_r) = plt.subplots(2, 1, figsize=(11, 6.5), sharex=True)
    for col, (name, truth, imu) in enumerate((("roll", series["body_rpy_rad"][:, 0], series["imu_roll_rad"]),
                                             ("pitch", series["body_rpy_rad"][:, 1], series["imu_pitch_rad"]))):
        ax_a.plot(x, np.degrees(truth), color=f"C{col}", lw=1.2, label=f"{name} (ground truth)")
        ax_a.plot(x, np.degrees(imu), color=f"C{col}", lw=0.6, alpha=0.6, ls=":", label=f"{name} (IMU)")
    ax_a.set_ylabel("angle (deg)")
    ax_a.legend(fontsize=8, ncol=2)
    ax_r.plot(0.5 * (edges[:-1] + edges[1:]), 100 * mt.roughness_along_x(ra, x, edges), "o-", color="tab:green")
    ax_r.set(xlabel="body x0 (m)", ylabel="R_a (cm), per 10 cm")
    field = (sc.terrain.start_x_m, sc.terrain.start_x_m + sc.terrain.length_m)
    for ax in (ax_a, ax_r):
        ax.axvspan(*field, color="0.93", zorder=0)
        ax.grid(alpha=0.3)
    ax_a.set_title(f"{sc.name}: body attitude along the path (grey: body centre above the heightfield)")
    ax_r.set_title("Proprioceptive roughness R_a from the stance feet (FK + IMU)")
    fig.tight_layout()
    show(fig, out / "08_what_the_robot_felt.png")


# %%
def own_terrain_type(out):
    """5. A new terrain type in one file (tutorials/my_stairs.py), selected by my_stairs.yaml, climbed."""
    sc = load_scenario(STAIRS_FILE)  # imports my_stairs.py and validates the section with its StairsConfig
    print(f"\n{STAIRS_FILE.name}: terrain type {Path(sc.terrain.type).name}, validated by its own "
          f"{type(sc.terrain).__name__}: {sc.terrain.model_dump()}")
    try:
        load_scenario(STAIRS_FILE, ["terrain.rise=0.03"])
    except ScenarioError as exc:
        print(f"  its keys are checked like the built-in ones: {exc}")
    result = run_scenario(sc)
    body = result.series["body_pos_m"]
    terrain = make_terrain(sc.terrain, random_streams(sc.seed)["terrain"], start=sc.start)
    top_m = sc.terrain.steps * sc.terrain.rise_m
    print(f"run: {result.status}, {result.metrics['distance_m']:.2f} m; the body rose "
          f"{100 * (body[-1, 2] - body[0, 2]):.1f} cm (top of the stairs: {100 * top_m:.0f} cm)")
    x = np.linspace(body[:, 0].min() - 0.1, body[:, 0].max() + 0.3, 600)
    fig, ax = plt.subplots(figsize=(11, 4))
    ax.fill_between(x, 100 * terrain.height_at(x, np.zeros_like(x)), color="0.8", label="stairs (height_at, y0 = 0)")
    ax.plot(body[:, 0], 100 * body[:, 2], "k-", label="body centre height")
    ax.set(xlabel="x0 (m)", ylabel="height (cm)", title=f"{sc.name}: a terrain type from one file, climbed")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    show(fig, out / "08_stairs.png")


# %% [markdown]
# ## Options
# A script takes them from its command line (`--out DIR`);
# a notebook has none and takes them from `ARGV` in the next cell (tagged `parameters`: papermill and the
# tests replace it), e.g. `ARGV = ["--out", "/tmp/figures"]`.

# %% tags=["parameters"]
ARGV: list[str] = []  # the notebook's command line; a script reads sys.argv instead

# %%
parser = argparse.ArgumentParser(description="Tutorial 08 -- your own terrain: write, validate, run, look")
parser.add_argument("--out", default=OUT_DIR, help="folder for the PNGs")
out = Path(tutorial_args(parser, ARGV).out)
out.mkdir(parents=True, exist_ok=True)

# %% [markdown]
# ## 1. Load and validate: any problem raises ScenarioError before anything is simulated

# %%
sc = load_scenario(MY_FILE)
print(f"{MY_FILE.name} is valid: {sc.name!r}, terrain {sc.terrain.type}, {sc.duration_s:g} s, "
      f"controller {sc.controller.leg}{' + inclination' if sc.controller.inclination else ''}")
print("resolved terrain section (defaults filled in):", sc.terrain.model_dump())
(out / "my_terrain_resolved.yaml").write_text(sc.to_yaml())  # the complete record of the run
print(f"full resolved scenario written to {out / 'my_terrain_resolved.yaml'}")

# %% [markdown]
# ## 2. Broken copies and their one-line errors

# %%
show_validation(out)

# %% [markdown]
# ## 3.-4. Run it, exactly as `weaver run tutorials/my_terrain.yaml` would, and look at what the robot felt

# %%
result = run_scenario(sc)
m = result.metrics
print(f"\nrun: {result.status} after {m['duration_s']:.1f} s ({result.wall_time_s:.1f} s wall): "
      f"{m['distance_m']:.2f} m at {m['mean_velocity_mps']:.3f} m/s, CoT {float(m['cot']):.1f}, "
      f"R_a {100 * m['roughness_ra_m']:.2f} cm, slip {1000 * m['foot_slip_m']:.1f} mm per stance")
fig_terrain(sc, result.series, out)

# %%
fig_felt(sc, result.series, out)
print("R_a is largest where the front feet already stand on the meadow and the rear feet still on the floor: it "
      "measures the\nheight differences between the stance feet, i.e. the ground on the scale of the footprint, "
      "not the bumps under one foot.")

# %% [markdown]
# ## 5. A terrain type of your own, in one file

# %%
own_terrain_type(out)
print(f"wrote {sorted(p.name for p in out.glob('08_*.png'))} to {out}")

# %% [markdown]
# ## Exercise
# (a) Make the meadow bumpier step by step (amplitude_m up, correlation_m down). Validate first -- which
#     limits does the file hit, and what do the messages say? At what amplitude does the robot get stuck
#     (result.status "stuck") with impedance + inclination, and with "controller.leg=position"?
#
# (b) Make your own terrain type from tutorials/my_stairs.py: stairs going down again after the landing,
#     or a ramp with steps on it (combine Ramp from weaver_sandbox/sim/terrain/components.py with Steps). Add
#     its keys to the config class with limits, select it in a copy of my_stairs.yaml, and check that
#     height_at matches the built bodies (tests/sim/terrain/test_terrain_plugins.py does it with ray tests). How high a
#     step does the robot climb with impedance + inclination, and with "controller.leg=position"?
#
# (c) Lower the friction to 0.5 and then 0.3. Which metric shows it first: foot_slip_m, the velocity, or the CoT?
