"""Parameter sweeps: many runs of scenario variants on local worker processes or a Dask cluster.

A sweep file (YAML, validated strictly like a scenario) names one or more base scenarios, the
scenario keys to vary (dotted override paths, exactly as ``weaver run --set`` takes them), how many
seeds to run per design point and which metrics to aggregate::

    name: impedance_grid
    base: flat                      # or a list: [flat, rubble]; names or paths (relative to this file)
    set: [duration_s=20, controller.leg=impedance]   # fixed overrides of every run
    grid:                           # full factorial, keys in file order (the last varies fastest)
      controller.leg_params.omega0_rad_s: [0.5, 0.89, 1.5]
      controller.leg_params.damping_ratio: [0.4, 0.7, 1.0]
    random:                         # optional: `count` points drawn from distributions
      count: 20                     # (crossed with the grid when both are given)
      params:
        controller.leg_params.time_scale: {uniform: [10, 40]}   # uniform, loguniform, integers, choice
    seeds: 3                        # runs per design point
    common_seeds: false             # true: every point runs the same seeds (paired comparisons)
    root_seed: 0
    metrics: [cot, distance_m, mean_power_w, roll_var_rad2]
    plot: {metric: cot, x: controller.leg_params.omega0_rad_s, y: controller.leg_params.damping_ratio}

The design is expanded in a fixed order (base, grid point, random point, seed replicate) and every run
gets its index in it. Seeds come from ``SeedSequence(root_seed)`` by the formula of every batch: run i
gets ``batch.run_seed(root_seed, i)`` (or ``batch.run_seed(root_seed, replicate)`` with ``common_seeds``),
so the results do not depend on the number of workers or the order runs finish in. Sweeping ``seed`` itself
sets the seeds explicitly (then ``seeds`` must be 1).

Every run is validated before anything starts (scenario overrides and controller plug-in parameters),
so a typo fails at once with one line naming the file, the key and the problem.

Output folder::

    DIR/design.json     the expanded design: one entry per run (run_id, index, point, overrides, seed)
    DIR/runs/ID.json    one small file per finished run (written atomically as it finishes)
    DIR/sweep.csv       one row per run: design columns, status, the chosen metrics, wall time
    DIR/summary.csv     one row per design point: mean, std and count of each metric over its seeds
    DIR/*.png           heat maps / line plots of the plot metric per base scenario
    DIR/.weaver-sweep-written.json   the size of each file above the last aggregation wrote: a re-run
                        refuses to overwrite one the user changed since

The run id is a digest of the fully resolved scenario, so a re-run skips every run whose file exists
(and never mixes in results of a changed scenario file or override); after an interruption nothing
finished is lost and nothing is repeated. Delete ``DIR/runs`` to recompute after a code change.

Modules: :mod:`.model` (the file), :mod:`.design` (expansion, :func:`load_sweep`), :mod:`.execute`
(:func:`run_sweep` on a :class:`batch.Pool`), :mod:`.records` (the folder's files), :mod:`.aggregate`,
:mod:`.plots`.
"""

from weaver_sandbox.studies.sweep.aggregate import aggregate, metric_value, point_summary
from weaver_sandbox.studies.sweep.design import Sweep, SweepRun, load_sweep, run_id, yaml_scalar
from weaver_sandbox.studies.sweep.execute import SweepOutcome, run_sweep
from weaver_sandbox.studies.sweep.model import DEFAULT_METRICS, MAX_RUNS, SweepError, SweepFile
from weaver_sandbox.studies.sweep.records import (
    VOLATILE_KEYS,
    comparable,
    load_records,
    overwrite_problem,
    run_file,
    write_design,
)
from weaver_sandbox.viz.sweep import MAX_PLOTS, plot_sweep

__all__ = [
    "DEFAULT_METRICS", "MAX_PLOTS", "MAX_RUNS", "VOLATILE_KEYS", "Sweep", "SweepError", "SweepFile", "SweepOutcome",
    "SweepRun", "aggregate", "comparable", "load_records", "load_sweep", "metric_value", "plot_sweep",
    "overwrite_problem", "point_summary", "run_file", "run_id", "run_sweep", "write_design", "yaml_scalar",
]
