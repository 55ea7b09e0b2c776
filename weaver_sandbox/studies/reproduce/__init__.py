"""``weaver reproduce``: the paper's experiments (section IV), analysed beside the paper's numbers.

:func:`plan_reproduction` lists the runs of every experiment (:mod:`.plan`), :func:`analyse` turns their
records into one JSON-ready dict (:mod:`.analysis`, with the paper's :mod:`.claims` (:mod:`.verdicts`) and their
:mod:`.evidence`), :func:`report_markdown` writes it as Markdown (:mod:`.markdown`) and
:func:`write_report` writes report.md, reproduce.json, runs.csv and the figures (:mod:`weaver_sandbox.viz.reproduce`).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from weaver_sandbox.studies import batch as bx
from weaver_sandbox.studies.batch.tables import records_csv
from weaver_sandbox.studies.reproduce.analysis import analyse, analyse_testbed
from weaver_sandbox.studies.reproduce.markdown import report_markdown
from weaver_sandbox.studies.reproduce.plan import IMPEDANCE, POSITION, SETS, ReproduceConfig, plan_reproduction
from weaver_sandbox.viz.reproduce import write_figures

__all__ = ["IMPEDANCE", "POSITION", "SETS", "ReproduceConfig", "analyse", "analyse_testbed", "plan_reproduction",
           "report_markdown", "write_report"]


def write_report(records: Sequence[bx.RunRecord], cfg: ReproduceConfig, folder: Path,
                 wall_time_s: float | None = None, figures: bool = True, commit: str | None = None) -> dict:
    """report.md, reproduce.json, runs.csv and the figures into ``folder``; returns the analysis with the
    ``commit`` the runs came from: give the one read before the runs started (:func:`.readme.git_commit`),
    since the checkout can change while they run; None reads it now."""
    from weaver_sandbox.io.results import atomic_write_json, atomic_write_text
    from weaver_sandbox.studies.reproduce.readme import git_commit

    a = analyse(records, cfg, wall_time_s)
    a["commit"] = commit or git_commit()
    figs = write_figures(records, a, folder) if figures else {}
    atomic_write_text(folder / "runs.csv", records_csv(records))
    atomic_write_json(folder / "reproduce.json", a)
    atomic_write_text(folder / "report.md", report_markdown(a, figs))
    return a
