"""The batch engine: many runs of scenarios, used by ``weaver compare``, ``incline``, ``reproduce`` and
``sweep``.

* :mod:`.seeds`: run ``k`` of a batch gets child ``k`` of ``SeedSequence(root_seed)`` (:func:`run_seed`).
* :mod:`.spec`: :class:`RunSpec` -> :func:`execute_run` -> :class:`RunRecord`, :func:`check_specs`.
* :mod:`.pool`: serial / local processes / Dask (:func:`make_pool`, :func:`run_many`); every worker
  restores the parent's run-time plug-in registrations.
* :mod:`.stats`: mean +- std per group (:func:`aggregate`), S_roll / S_pitch (:func:`variance_reduction_table`).
* :mod:`.tables`: number formats, Markdown and CSV tables.
* :mod:`.run_folder`: one run's results folder (:func:`save_run`) and CLI options as overrides.
"""

from weaver_sandbox.studies.batch.pool import (
    REGISTRIES,
    DaskExtraMissing,
    Pool,
    PoolError,
    SerialExecutor,
    completed,
    default_workers,
    make_pool,
    registry_snapshots,
    restore_registrations,
    run_many,
    running,
    stop_pool,
)
from weaver_sandbox.studies.batch.run_folder import (
    HEADLINE_METRICS,
    controller_label,
    ordered_metrics,
    run_overrides,
    save_run,
)
from weaver_sandbox.studies.batch.seeds import derive_seeds, run_seed
from weaver_sandbox.studies.batch.spec import (
    KEPT_SERIES,
    MAX_REPEATS,
    BatchGone,
    ExperimentInputError,
    RunRecord,
    RunSpec,
    check_controller,
    check_repeats,
    check_specs,
    execute_run,
    place_specs,
)
from weaver_sandbox.studies.batch.stats import (
    SUMMARY_METRICS,
    aggregate,
    group_records,
    metric_stats,
    segment_ranges,
    to_float,
    variance_reduction_table,
    variance_reductions,
)
from weaver_sandbox.studies.batch.tables import (
    csv_cell,
    csv_text,
    fmt_num,
    fmt_stats,
    fmt_statuses,
    markdown_table,
    records_csv,
    summary_csv,
)

__all__ = [
    "HEADLINE_METRICS", "KEPT_SERIES", "REGISTRIES", "SUMMARY_METRICS", "BatchGone", "DaskExtraMissing",
    "ExperimentInputError", "MAX_REPEATS",
    "Pool", "PoolError", "RunRecord", "RunSpec", "SerialExecutor", "aggregate", "check_controller", "check_repeats",
    "check_specs",
    "completed", "controller_label", "csv_cell", "csv_text", "default_workers", "derive_seeds", "execute_run",
    "fmt_num", "fmt_stats", "fmt_statuses", "group_records", "make_pool", "markdown_table", "metric_stats",
    "ordered_metrics", "place_specs", "records_csv", "registry_snapshots", "restore_registrations", "run_many",
    "run_overrides", "run_seed", "running", "save_run", "segment_ranges", "stop_pool", "summary_csv", "to_float",
    "variance_reduction_table", "variance_reductions",
]
