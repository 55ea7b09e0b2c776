"""The batch engine: many runs of scenarios, used by ``weaver compare``, ``incline``, ``reproduce`` and
``sweep``.

* :mod:`.seeds`: run ``k`` of a batch gets child ``k`` of ``SeedSequence(root_seed)`` (:func:`run_seed`).
* :mod:`.spec`: :class:`RunSpec` -> :func:`execute_run` -> :class:`RunRecord`, :func:`check_specs`.
* :mod:`.pool`: serial / local processes / Dask (:func:`make_pool`, :func:`run_many`); every worker
  restores the parent's run-time plug-in registrations.
* :mod:`.stats`: mean +- std per group (:func:`aggregate`), S_roll / S_pitch (:func:`variance_reduction_table`).
* :mod:`.tables`: number formats, Markdown and CSV tables.
* :mod:`.run_folder`: one run's results folder (:func:`save_run`) and CLI options as overrides.

The package exports the engine's public API only (below); helpers such as the table formats
(:mod:`.tables`), the pool's internals or the metric ordering are imported from their modules.
"""

from weaver_sandbox.studies.batch.pool import Pool, PoolError, default_workers, make_pool, run_many
from weaver_sandbox.studies.batch.run_folder import run_overrides, save_run
from weaver_sandbox.studies.batch.seeds import derive_seeds, run_seed
from weaver_sandbox.studies.batch.spec import (
    BatchGone,
    ExperimentInputError,
    RunRecord,
    RunSpec,
    check_repeats,
    check_specs,
    execute_run,
    place_specs,
)
from weaver_sandbox.studies.batch.stats import aggregate, metric_stats, variance_reduction_table

__all__ = [
    "BatchGone", "ExperimentInputError", "Pool", "PoolError", "RunRecord", "RunSpec", "aggregate", "check_repeats",
    "check_specs", "default_workers", "derive_seeds", "execute_run", "make_pool", "metric_stats", "place_specs",
    "run_many", "run_overrides", "run_seed", "save_run", "variance_reduction_table",
]
