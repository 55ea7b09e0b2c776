# %% [markdown]
# # Tutorial 11 -- tuning the impedance with a black-box search in the Gymnasium environment.
#
# The paper sets its impedance by hand (omega0 = 0.89 rad/s, D = 0.7, c = 1044 N/m). Here a small CMA-ES
# search (the ``cma`` package of the ``gym`` extra; random search without it) picks omega0 and D in
# ``weaver/HexapodFlat-v0`` -- on flat ground only -- and `weaver compare` then puts the found setting
# beside the paper's on flat and on the 20 deg slope it never saw.
#
# What you learn:
#   1. the environment: what it observes (only what the robot senses), what the ``impedance`` action
#      means (omega0 and D mapped from [-1, 1]), and the episode's cost of transport from its ``info``;
#   2. a black-box search over two parameters: each evaluation is one seeded episode holding one
#      setting, the objective the episode's CoT (energy / (m g distance)), a fall costs a large penalty;
#   3. the searched "policy" is only a parameter setting, so it deploys as a leg plug-in file
#      (``tuned_impedance.py``): it runs wherever a controller runs -- `weaver run`, `weaver compare`,
#      and `weaver hardware run` under the adapter's same joint, velocity and torque-off limits;
#   4. whether tuning on flat ground carries over to a slope: CoT of both settings on flat and slope_20.
#
# As a script, from the repository root:
#
# ```
# Run:  python tutorials/11_tune_impedance.py --out results/tutorial_11          (reduced scope, ~2.5 min)
#       python tutorials/11_tune_impedance.py --out results/tutorial_11 --quick  (shorter still: what the tests run)
#       python tutorials/11_tune_impedance.py --out results/tutorial_11 --full   (larger search, 3 runs, + rubble)
# The comparison from a shell, in the repository root (after a run wrote the plug-in file):
#       weaver compare flat slope_20 --runs 3 --out results/tuned --controllers \\
#           impedance+inclination,results/tutorial_11/tuned_impedance.py:TunedImpedance+inclination
# ```

# %%
import argparse
import json
import time
from dataclasses import dataclass
from pathlib import Path

from weaver_sandbox.viz.notebook import headless_unless_notebook, show, tutorial_args

headless_unless_notebook()  # a script draws into files (Agg); a notebook shows the figures inline
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from click.testing import CliRunner  # noqa: E402

from weaver_sandbox.cli import main as weaver_cli  # noqa: E402
from weaver_sandbox.core.controllers.policy import impedance_action, impedance_setting  # noqa: E402
from weaver_sandbox.core.paper import IMPEDANCE_DAMPING_RATIO, IMPEDANCE_OMEGA0_RAD_S  # noqa: E402
from weaver_sandbox.core.robot import WEAVER  # noqa: E402
from weaver_sandbox.envs import WeaverEnv  # noqa: E402
from weaver_sandbox.studies.experiments.sets import parse_controller_set  # noqa: E402

OUT_DIR = "results/tutorial_11"
PAPER_SET = "impedance+inclination"
#: The episode's CoT when the robot fell or made no progress: worse than any walking setting.
PENALTY_COT = 100.0


# %%
@dataclass(frozen=True)
class Scope:
    """How much the tutorial simulates: episode length (s), CMA-ES population and generations, the seeds
    each setting is evaluated on, compare's runs per set and its run length (None: each scenario's own),
    its scenarios and whether compare draws its own figures."""

    episode_s: float = 6.0
    popsize: int = 6
    generations: int = 5
    seeds: tuple[int, ...] = (0,)
    runs: int = 1
    duration_s: float | None = None
    scenarios: tuple[str, ...] = ("flat", "slope_20")
    plots: bool = False


DEFAULT = Scope()
FULL = Scope(episode_s=8.0, popsize=8, generations=8, seeds=(0, 1), runs=3, scenarios=("flat", "slope_20", "rubble"),
             plots=True)
QUICK = Scope(episode_s=1.5, popsize=3, generations=1, duration_s=2.0)


# %%
def episode_cot(env: WeaverEnv, action: np.ndarray, seed: int) -> float:
    """One episode holding ``action``: its CoT = sum of energy / (m g sum of forward progress)."""
    env.reset(seed=seed)
    energy = progress = 0.0
    done = failed = False
    while not done:
        _, _, terminated, truncated, info = env.step(action)
        energy += info["energy_j"]
        progress += info["progress_m"]
        done = terminated or truncated
        failed = terminated and info["status"] != "goal reached"
    if failed or progress <= 1e-3:
        return PENALTY_COT
    return energy / (WEAVER.weight_n * progress)


# %%
def search(scope: Scope) -> tuple[np.ndarray, list[tuple[np.ndarray, float]]]:
    """2. CMA-ES (random search without ``cma``) over the 2-D impedance action, started at the paper's."""
    env = WeaverEnv("flat", action="impedance", max_episode_s=scope.episode_s,
                    overrides=["controller.inclination=true"])
    print(f"observation {env.observation_space.shape}, action {env.action_space.shape} in [-1, 1] -> "
          f"omega0, D; paper's setting as an action: {np.round(impedance_action(), 3)}")
    history: list[tuple[np.ndarray, float]] = []

    def objective(x) -> float:
        cot = float(np.mean([episode_cot(env, np.asarray(x), s) for s in scope.seeds]))
        history.append((np.asarray(x, dtype=float).copy(), cot))
        st = impedance_setting(x)
        print(f"  eval {len(history):3d}: omega0 {st['omega0_rad_s']:.3f} rad/s, D {st['damping_ratio']:.3f} "
              f"-> CoT {cot:.3f}")
        return cot

    objective(impedance_action())  # the paper's setting, the baseline of the search
    try:
        import cma
    except ImportError:
        cma = None
    if cma is None:
        rng = np.random.default_rng(0)
        for x in rng.uniform(-1, 1, (scope.popsize * scope.generations, 2)):
            objective(x)
    else:
        es = cma.CMAEvolutionStrategy(impedance_action(), 0.3, {"bounds": [-1, 1], "popsize": scope.popsize,
                                                                "seed": 1, "verbose": -9})
        for _ in range(scope.generations):
            xs = es.ask()
            es.tell(xs, [objective(x) for x in xs])
    env.close()
    best = min(history, key=lambda h: h[1])[0]
    return best, history


# %%
def write_plugin(out: Path, setting: dict[str, float]) -> Path:
    """3. The found setting as a leg plug-in file: the impedance plug-in with other defaults."""
    path = out / "tuned_impedance.py"
    path.write_text(f'''"""Tutorial 11's impedance, searched on flat ground (weaver/HexapodFlat-v0)."""

from dataclasses import dataclass
from typing import Annotated

from annotated_types import Ge, Gt

from weaver_sandbox.core.controllers.impedance import ImpedanceLegController, ImpedanceParams
from weaver_sandbox.core.params import Param


@dataclass(frozen=True)
class TunedImpedanceParams(ImpedanceParams):
    """The impedance plug-in's parameters with the searched omega0 and D as defaults."""

    omega0_rad_s: Annotated[float, Gt(0), Param("rad/s", "natural frequency on the virtual clock")] = \\
        {setting["omega0_rad_s"]!r}
    damping_ratio: Annotated[float, Ge(0), Param("-", "damping ratio D")] = {setting["damping_ratio"]!r}


class TunedImpedance(ImpedanceLegController):
    """Eq. (20)/(21) with the searched setting."""

    Params = TunedImpedanceParams
''')
    return path


# %%
def compare(out: Path, scope: Scope, plugin: Path) -> dict:
    """4. `weaver compare` of the paper's and the found setting; {scenario: {"paper"|"tuned": [CoT per run]}}."""
    tuned_set = f"{plugin}:TunedImpedance+inclination"
    folder = out / "compare"
    args = ["compare", *scope.scenarios, "--controllers", f"{PAPER_SET},{tuned_set}", "--out", str(folder),
            "--overwrite", "--workers", "2", "--runs", str(scope.runs)]
    if scope.duration_s is not None:
        args += ["--duration", str(scope.duration_s)]
    if not scope.plots:
        args += ["--no-plots"]
    print("weaver " + " ".join(args))
    result = CliRunner().invoke(weaver_cli, args, catch_exceptions=False)
    print(result.output[-3000:])
    if result.exit_code != 0:
        raise SystemExit(f"weaver compare failed with exit code {result.exit_code}")
    cots: dict = {}
    for scenario in scope.scenarios:
        for key, text in (("paper", PAPER_SET), ("tuned", tuned_set)):
            runs = sorted((folder / "runs" / scenario / parse_controller_set(text).slug).glob("run*"))
            cots.setdefault(scenario, {})[key] = [json.loads((d / "metrics.json").read_text()).get("cot")
                                                  for d in runs]
    return cots


# %%
def figure(out: Path, history, best: np.ndarray, cots: dict) -> Path:
    """The search in the (omega0, D) plane and the CoT of both settings per scenario."""
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    pts = np.array([list(impedance_setting(x).values()) for x, _ in history])
    vals = np.array([c for _, c in history])
    sc = ax1.scatter(pts[:, 0], pts[:, 1], c=np.minimum(vals, np.nanmin(vals) * 3), cmap="viridis")
    fig.colorbar(sc, ax=ax1, label="episode CoT (flat)")
    b = impedance_setting(best)
    ax1.plot(IMPEDANCE_OMEGA0_RAD_S, IMPEDANCE_DAMPING_RATIO, "r^", ms=10, label="paper")
    ax1.plot(b["omega0_rad_s"], b["damping_ratio"], "k*", ms=14, label="found")
    ax1.set(xlabel="omega0 (rad/s, virtual clock)", ylabel="damping ratio D", title="search on flat ground")
    ax1.legend()
    names = list(cots)
    w = 0.38
    for k, (key, color) in enumerate((("paper", "tab:red"), ("tuned", "tab:blue"))):
        means = [_mean(cots[n][key]) for n in names]
        ax2.bar(np.arange(len(names)) + (k - 0.5) * w, means, w, color=color, label=key)
    ax2.set_xticks(range(len(names)), names)
    ax2.set(ylabel="CoT (eq. 22)", title="weaver compare: impedance + inclination", ylim=(0, None))
    ax2.legend()
    fig.tight_layout()
    return show(fig, out / "11_tuned_impedance.png", dpi=110)


# %%
def _mean(values) -> float:
    finite = [v for v in values if v is not None and np.isfinite(v)]
    return float(np.mean(finite)) if finite else float("nan")


# %% [markdown]
# ## Options
# A script takes them from its command line (`--out DIR`, `--quick` or `--full`); a notebook has none and
# takes them from `ARGV` in the next cell (tagged `parameters`: papermill and the tests replace it), e.g.
# `ARGV = ["--quick"]`.
#
# The code cells below run only `if __name__ == "__main__"`, true in a script and in a notebook: `weaver compare`
# starts worker processes that re-import this file (multiprocessing's spawn) and must find only its definitions.

# %% tags=["parameters"]
ARGV: list[str] = []  # the notebook's command line; a script reads sys.argv instead

# %%
if __name__ == "__main__":
    ap = argparse.ArgumentParser(description="Tutorial 11 -- tuning the impedance with a black-box search")
    ap.add_argument("--out", default=OUT_DIR, help="output folder")
    ap.add_argument("--quick", action="store_true", help="a tiny search and short compare runs (the tests)")
    ap.add_argument("--full", action="store_true", help="a larger search, 3 runs per set, and rubble")
    args = tutorial_args(ap, ARGV)
    scope = QUICK if args.quick else FULL if args.full else DEFAULT
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()

# %% [markdown]
# ## 1. The search on flat ground: CMA-ES over omega0 and D, one seeded episode per evaluation

# %%
if __name__ == "__main__":
    best, history = search(scope)
    setting = impedance_setting(best)
    print(f"found on flat: omega0 {setting['omega0_rad_s']:.3f} rad/s, D {setting['damping_ratio']:.3f} "
          f"(paper: {IMPEDANCE_OMEGA0_RAD_S}, {IMPEDANCE_DAMPING_RATIO}) after {len(history)} episodes, "
          f"{time.perf_counter() - t0:.0f} s")

# %% [markdown]
# ## 2. The found setting as a leg plug-in file: it runs wherever a controller runs

# %%
if __name__ == "__main__":
    plugin = write_plugin(out, setting)
    print(f"as a plug-in: {plugin}; on the robot (dry run first):\n"
          f"  weaver hardware run --controller {plugin}:TunedImpedance --forward-mps 0.1 --dry-run")

# %% [markdown]
# ## 3. `weaver compare`: the paper's setting and the found one on flat ground and on the slope it never saw

# %%
if __name__ == "__main__":
    cots = compare(out, scope, plugin)
    print("CoT (mean over runs)      paper     tuned")
    for name, c in cots.items():
        print(f"  {name:22s} {_mean(c['paper']):8.3f}  {_mean(c['tuned']):8.3f}")
    summary = {"found": setting, "paper": {"omega0_rad_s": IMPEDANCE_OMEGA0_RAD_S,
                                           "damping_ratio": IMPEDANCE_DAMPING_RATIO},
               "episodes": len(history), "cot": cots}
    (out / "tuned_impedance.json").write_text(json.dumps(summary, indent=2))
    print(f"figure: {figure(out, history, best, cots)}; total {time.perf_counter() - t0:.0f} s")

# %% [markdown]
# ## Exercise
# (a) On flat ground the search runs to the lowest omega0 of the action's box (0.3 rad/s): widen
#     IMPEDANCE_BOUNDS in weaver_sandbox/core/controllers/policy.py (or pass a position-control baseline to
#     compare: --controllers position+inclination,...). Does the CoT keep falling toward position control?
# (b) Tune on slope_20 instead (WeaverEnv("slope_20", ...), episodes long enough to reach the incline) and
#     compare again on flat: does a setting tuned on one terrain ever win on the other?
# (c) Let the setting change per tick: a policy of the observation (e.g. a linear map of IMU pitch to the
#     action) in PolicyController(policy, "impedance", stack); search its two or three weights instead.
