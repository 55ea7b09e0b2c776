# %% [markdown]
# # Tutorial 07 -- your own controller: a leg plug-in in a file of your own, compared with the built-ins
#
# What you learn:
#   1. the plug-in protocol: a class with ``kind = "leg"``, a ``Params`` dataclass (its fields are the
#      parameters, checked when the stack is built) and reset(obs, ctx) / step(obs, ctx) -> LegCommand;
#      tutorials/my_controller.py is a complete example ("compliant position": a spring with a dead band);
#   2. how the registry finds it: by "file.py:Class" (relative paths from the working directory), by a
#      short name you register, or by an entry point of an installed package;
#   3. selecting it in a scenario (controller.leg=..., controller.leg_params.*=...) and watching what it
#      does: the force it estimates from the motor currents, the share it expects, how far the foot yields;
#   4. comparing it with the built-in position and impedance plug-ins with `weaver compare`: paired seeded
#      runs, mean +- std, and S_i (eq. 23) against position control.
#
# As a script, from the repository root:
#
# ```
# Run:  python tutorials/07_your_own_controller.py --out results/tutorial_07   (a PNG here + compare's)
#       add --quick for a first look: every step, shorter runs (what the tests run; the numbers then mean little)
# The comparison from a shell, in the repository root:
#       weaver compare flat --runs 2 --duration 6 --out results/ex07 \
#           --controllers "position,impedance,tutorials/my_controller.py:CompliantPositionController" \
#           --set "terrain={type: blocks, start_x_m: 0.3, length_m: 1.0, min_height_m: 0.005, max_height_m: 0.04}"
# (the script writes that terrain into a scenario file of its own, blocks_field.yaml, and registers the short
# name "compliant" for the plug-in first, so its tables read better; the name is registered in the script's
# process, and compare's worker processes (--workers 2) restore the registrations of the process that
# started them, so they know it too)
# ```

# %%
import argparse
import json
import os
from dataclasses import dataclass
from pathlib import Path

from weaver_sandbox.viz.notebook import headless_unless_notebook, show, tutorial_args

headless_unless_notebook()  # a script draws into files (Agg); a notebook shows the figures inline
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from click.testing import CliRunner  # noqa: E402

from weaver_sandbox.cli import main as weaver_cli  # noqa: E402
from weaver_sandbox.config.scenario import load_scenario  # noqa: E402
from weaver_sandbox.core.controllers import registry  # noqa: E402
from weaver_sandbox.core.estimation import foot_forces_coxa, static_load_shares, up_in_body  # noqa: E402
from weaver_sandbox.core.robot import WEAVER  # noqa: E402
from weaver_sandbox.studies.runner import run_scenario  # noqa: E402

OUT_DIR = "results/tutorial_07"
HERE = Path(__file__).resolve().parent if "__file__" in globals() else Path.cwd()  # a notebook runs in its folder
REPO = HERE.parent
TARGET = "tutorials/my_controller.py:CompliantPositionController"  # relative to REPO, the working directory below
CLASS = TARGET.split(":")[-1]
BLOCKS = "terrain={type: blocks, start_x_m: 0.3, length_m: 1.0, min_height_m: 0.005, max_height_m: 0.04}"


# %%
@dataclass(frozen=True)
class Scope:
    """How much the tutorial simulates: compare's runs per controller and the length (s of simulated time) of
    every run, compare's and the one of step 3. FULL is the tutorial; QUICK (--quick) runs every step with
    half-length runs (still two per controller: compare's verdict needs a spread)."""

    runs: int = 2
    duration_s: float = 6.0


FULL = Scope()
QUICK = Scope(duration_s=3.0)


# %%
def inspect_plugin():
    """1.-2. Load the class from the file, list its parameters, and see a bad parameter rejected."""
    cls = registry.load(TARGET)
    print(f"{TARGET} -> {cls.__name__}, kind {cls.kind!r}")
    print(f"  parameters and defaults: {registry.parameters(TARGET)}")
    for bad in ({"stiffness_n_per_m": -5.0}, {"stifness_n_per_m": 3000.0}):
        try:
            registry.make(TARGET, **bad)
        except ValueError as exc:
            print(f"  {bad} -> ValueError: {exc}")
    # A short name for it, in this process (a package makes it permanent with an entry point in its
    # pyproject.toml: [project.entry-points."weaver_sandbox.controllers"] compliant = "pkg.module:Class").
    registry.register("compliant", TARGET)
    print(f"  registered as 'compliant'; leg plug-ins now: {registry.available('leg')}")


# %%
def what_it_sees(out, duration_s):
    """3. One run on the blocks with a stiffer spring (a leg_params override), then the controller's inputs
    recomputed from the recorded series, and the foot heights that result."""
    sc = load_scenario("flat", [f"controller.leg={TARGET}", "controller.leg_params.stiffness_n_per_m=1500",
                                BLOCKS, f"duration_s={duration_s}"])
    r = run_scenario(sc)
    s = r.series
    print(f"one run of {CLASS} (stiffness 1500 N/m): {r.status}, "
          f"{r.metrics['distance_m']:.2f} m, CoT {float(r.metrics['cot']):.1f}, {r.wall_time_s:.1f} s wall")
    leg = 0  # front left
    # The same estimate the plug-in makes every tick (without its 20 ms filter): eq. (3) from k_C I, and the
    # expected static share along z2. The gait's stance flags are not recorded; the contact flags are close.
    f_z2 = foot_forces_coxa(s["q_rad"], s["torque_est_nm"])[:, leg, 2]
    share = np.zeros(len(s["t_s"]))
    for k in range(len(share)):
        up = up_in_body(s["imu_roll_rad"][k], s["imu_pitch_rad"][k])
        share[k] = static_load_shares(s["foot_body_fk_m"][k], s["contact"][k], up, WEAVER.weight_n)[leg] * up[2]
    deadband = sc.controller.leg_params.get("deadband_n", registry.parameters(TARGET)["deadband_n"])
    t = s["t_s"]
    fig, (ax_f, ax_z) = plt.subplots(2, 1, figsize=(11, 6.5), sharex=True)
    ax_f.plot(t, f_z2, color="tab:blue", lw=1, label="F_z2 estimated from the currents (eq. 3)")
    ax_f.plot(t, share, color="k", lw=1, label="expected static share (stance feet)")
    ax_f.fill_between(t, share - deadband, share + deadband, where=s["contact"][:, leg], color="0.8",
                      label=f"dead band +-{deadband:g} N (stance only: in swing the foot relaxes to dz = 0)")
    ax_f.set(ylabel="force along z2 (N)", title=f"leg 1 (front left) on the blocks: what {CLASS} sees")
    ax_z.plot(t, 100 * s["foot_body_fk_m"][:, leg, 2], color="tab:green", lw=1, label="foot z1 in the body frame (FK)")
    ax_z.plot(t, np.where(s["contact"][:, leg], 100 * s["foot_body_fk_m"][:, leg, 2], np.nan), color="tab:green",
              lw=4, alpha=0.4, label="in contact")
    ax_z.set(xlabel="time (s)", ylabel="cm", title="...and where its foot goes: stance heights now follow the blocks")
    for ax in (ax_f, ax_z):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    show(fig, out / "07_what_my_controller_sees.png")


# %%
def compare(out, scope):
    """4. `weaver compare`, called in this process through click's test runner (the same as the shell command
    in the docstring). Working directory = the repository, so the relative file path resolves."""
    folder = (out / "compare").resolve()
    # The block field as a scenario file of its own (the resolved flat scenario with the terrain replaced), so
    # the tables and figures carry its name; compare takes built-in names and files alike.
    scenario_file = out / "blocks_field.yaml"
    scenario_file.write_text(load_scenario("flat", [BLOCKS, "name=blocks_field"]).to_yaml())
    args = ["compare", str(scenario_file), "--runs", str(scope.runs), "--duration", str(scope.duration_s),
            "--out", str(folder),
            "--controllers", "position,impedance,compliant",
            # "compliant" was registered in this process (inspect_plugin); every worker process of the pool
            # starts with a copy of this process's run-time registrations, so it knows the name too.
            "--workers", "2",
            "--overwrite"]  # a rerun of this tutorial replaces its own earlier comparison (only that)
    print("weaver " + " ".join(f'"{a}"' if " " in a else a for a in args))
    cwd = os.getcwd()
    os.chdir(REPO)
    try:
        result = CliRunner().invoke(weaver_cli, args, catch_exceptions=False)
    finally:
        os.chdir(cwd)
    print(result.output)
    if result.exit_code != 0:
        raise SystemExit(f"weaver compare failed with exit code {result.exit_code}")
    # Everything is also in files: comparison.json / .csv / .md and one folder per run.
    data = json.loads((folder / "comparison.json").read_text())
    summary = data["summary"]["blocks_field"]
    cot = {label: (s["metrics"]["cot"]["mean"], s["metrics"]["cot"]["std"]) for label, s in summary.items()}
    ranked = sorted(cot, key=lambda k: cot[k][0])
    (m0, s0), (m1, s1) = cot[ranked[0]], cot[ranked[1]]
    verdict = "clearly" if m0 + s0 < m1 - s1 else "but within the spread of"
    print(f"lowest CoT: {ranked[0]} ({m0:.2f} +- {s0:.2f}), {verdict} {ranked[1]} ({m1:.2f} +- {s1:.2f}) -- with "
          f"{scope.runs} runs each, use more (--runs 5) before you conclude. S_i reference: {data['reference']}")
    print(f"compare's figures: {sorted(p.name for p in folder.glob('*.png'))} in {folder}")


# %% [markdown]
# ## Options
# A script takes them from its command line (`--out DIR`, `--quick`);
# a notebook has none and takes them from `ARGV` in the next cell (tagged `parameters`: papermill and the
# tests replace it), e.g. `ARGV = ["--quick"]`.
#
# The code cells below run only `if __name__ == "__main__"`, true in a script and in a notebook: `weaver compare`
# starts worker processes that re-import this file (multiprocessing's spawn) and must find only its definitions.

# %% tags=["parameters"]
ARGV: list[str] = []  # the notebook's command line; a script reads sys.argv instead

# %%
if __name__ == "__main__":
    parser = argparse.ArgumentParser(description="Tutorial 07 -- your own controller: a leg plug-in of your own")
    parser.add_argument("--out", default=OUT_DIR, help="folder for the PNGs")
    parser.add_argument("--quick", action="store_true",
                        help="every step with half-length runs, in about half the time (what the test suite "
                             "runs); the numbers then mean little")
    args = tutorial_args(parser, ARGV)
    scope = QUICK if args.quick else FULL
    out = Path(args.out).resolve()
    out.mkdir(parents=True, exist_ok=True)

# %% [markdown]
# ## 1.-3. The plug-in, its parameters, and what it sees
# `tutorials/my_controller.py` is named relative to the repository root, so these steps run there.

# %%
if __name__ == "__main__":
    cwd = os.getcwd()
    os.chdir(REPO)
    try:
        inspect_plugin()
        what_it_sees(out, scope.duration_s)
    finally:
        os.chdir(cwd)

# %% [markdown]
# ## 4. `weaver compare` against the built-ins

# %%
if __name__ == "__main__":
    compare(out, scope)
    print(f"wrote {sorted(p.name for p in out.glob('07_*.png'))} to {out}")

# %% [markdown]
# ## Exercise
# (a) Change CompliantPositionController so that it only yields (no reaching down: target >= 0). Does it
#     still keep the body as level on the blocks? Which sign of dz does the impedance plug-in use more?
#
# (b) Make your own "stiff impedance" without writing any code: compare "impedance" with
#     controller.leg_params.c_virt_n_per_m=3000 against the default 1044 N/m on flat ground and on the blocks
#     (a --set applies to every controller; run weaver compare twice). The paper's discussion suggests
#     "a high stiffness setting ... for flat hard terrain": does the sandbox agree?
#
# (c) Add an obstacle reflex to your plug-in that does better than the built-in one (tutorial 04, exercise (c)):
#     return LegCommand(q, step_height_m=...) with a raised height for legs whose swing hits something.
#     How do you tell a real obstacle from the load a foot still carries at lift-off?
