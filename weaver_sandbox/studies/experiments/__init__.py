"""Experiments on top of the batch engine (:mod:`weaver_sandbox.studies.batch`).

* :mod:`.sets`: controller sets (``"name"`` or ``"name+inclination"``) and the reference set of eq. 23.
* :mod:`.comparison` (``weaver compare``): :func:`plan_comparison`, :func:`write_comparison`.
* :mod:`.incline` (``weaver incline``): :func:`plan_incline`, :func:`judge_walk`, :func:`judge_static`,
  :func:`incline_summary`; :mod:`.incline_report`: :func:`write_incline` and its tables
  (its figure: :mod:`weaver_sandbox.viz.incline`).
"""

from weaver_sandbox.studies.experiments.comparison import (
    TABLE_METRICS,
    comparison_markdown,
    comparison_plots,
    plan_comparison,
    testbed_bins,
    write_comparison,
)
from weaver_sandbox.studies.experiments.incline import (
    OK_STATUSES,
    STATIC_MAX_SLIP_M,
    STATIC_SCENARIO,
    WALK_MIN_PROGRESS_M,
    WALK_SCENARIO,
    climb_m,
    incline_criteria,
    incline_summary,
    judge_static,
    judge_walk,
    limit_of,
    parse_angles,
    plan_incline,
)
from weaver_sandbox.studies.experiments.incline_report import incline_markdown, write_incline
from weaver_sandbox.studies.experiments.sets import (
    DEFAULT_SETS,
    ControllerSet,
    parse_controller_set,
    parse_controller_sets,
    reference_set,
    slug,
)

__all__ = [
    "DEFAULT_SETS", "OK_STATUSES", "STATIC_MAX_SLIP_M", "STATIC_SCENARIO", "TABLE_METRICS", "WALK_MIN_PROGRESS_M",
    "WALK_SCENARIO", "ControllerSet", "climb_m", "comparison_markdown", "comparison_plots", "incline_criteria",
    "incline_markdown", "incline_summary", "judge_static", "judge_walk", "limit_of", "parse_angles",
    "parse_controller_set", "parse_controller_sets", "plan_comparison", "plan_incline",
    "reference_set", "slug", "testbed_bins", "write_comparison", "write_incline",
]
