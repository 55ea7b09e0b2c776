"""``weaver converge``: how the reproduction's metrics depend on the physics engine's settings.

* :mod:`.grid`: the settings (physics rate, solver iterations, ERP/CFM, rate + iteration combinations)
  and the measured cases (flat, testbed, incline verdicts), :func:`plan_study` -> batch run specs.
* :mod:`.analysis`: differences to the reference, the run-to-run spread, the choice of ``fast``.
* :mod:`weaver_sandbox.viz.converge`: one figure per swept axis and a summary.

:func:`write_study` writes ``converge.json`` (strict JSON) and the PNGs into a folder.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path

from weaver_sandbox.studies.converge.analysis import TOLERANCE, analyse, choose_fast, json_ready
from weaver_sandbox.studies.converge.grid import REFERENCE, Case, Setting, cases, plan_study, settings
from weaver_sandbox.viz.converge import write_figures

__all__ = ["REFERENCE", "TOLERANCE", "Case", "Setting", "analyse", "cases", "choose_fast", "json_ready",
           "plan_study", "settings", "write_figures", "write_study"]


def write_study(records: Sequence, grid: Sequence[Setting], study_cases: Sequence[Case], config: Mapping,
                folder: Path) -> dict:
    """Analyse ``records``, write ``converge.json`` and the figures into ``folder``; returns the analysis."""
    a = json_ready(analyse(records, grid, study_cases, config))
    a["figures"] = write_figures(a, folder)
    (folder / "converge.json").write_text(json.dumps(a, indent=1, allow_nan=False) + "\n")
    return a
