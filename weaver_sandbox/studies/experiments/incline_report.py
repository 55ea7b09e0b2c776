"""The incline limits as files: incline.json, incline.md (tables), incline_runs.csv and incline.png."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

from weaver_sandbox.io.results import atomic_write_json, atomic_write_text
from weaver_sandbox.studies.batch import RunRecord
from weaver_sandbox.studies.batch.tables import fmt_num, markdown_table, records_csv
from weaver_sandbox.studies.experiments.incline import incline_summary


def incline_markdown(summary: Mapping) -> str:
    """The incline limits as Markdown (limits table, then one row per tested angle)."""
    c = summary["criteria"]
    lines = ["# Incline limits", "",
             f"- walking up ({c['walk']['scenario']}): {c['walk']['success']}",
             f"- standing ({c['static']['scenario']}): {c['static']['success']}", ""]
    rows = []
    for label, kinds in summary["controllers"].items():
        w, s = kinds.get("walk", {}), kinds.get("static", {})
        rows.append([label, _deg(w.get("steepest_success_deg")), _deg(w.get("first_failure_deg")),
                     _deg(s.get("steepest_success_deg")), _deg(s.get("first_failure_deg"))])
    lines.append(markdown_table(["controller", "walks up to", "first walk failure", "stands up to",
                                 "first stand failure"], rows))
    for kind in ("walk", "static"):
        rows = []
        for label, kinds in summary["controllers"].items():
            for a in kinds.get(kind, {}).get("angles", []):
                extra = fmt_num(a.get("progress_m"), 3) if kind == "walk" else fmt_num(a.get("slip_m"), 3)
                rows.append([label, f"{a['angle_deg']:g}", "yes" if a["success"] else "no", a["status"], extra,
                             a["reason"]])
        if rows:
            lines += ["", f"## {'Walking up' if kind == 'walk' else 'Standing'}", ""]
            lines.append(markdown_table(["controller", "angle deg", "success", "status",
                                         "climbed m" if kind == "walk" else "slip m", "why"], rows))
    return "\n".join(lines) + "\n"


def _deg(v) -> str:
    return "none" if v is None else f"{v:g} deg"


def point_label(judgement: Mapping, kind: str) -> str:
    """What a point of incline.png says under its marker (two lines): the verdict and why, e.g. ``walks`` /
    ``goal_reached``, ``fails`` / ``climbed 4 cm`` (a run that completed without climbing enough)."""
    word = ("walks" if kind == "walk" else "stands") if judgement["success"] else "fails"
    if judgement["status"] != "completed":
        return f"{word}\n{judgement['status']}"
    if kind == "walk":
        return f"{word}\nclimbed {100 * judgement.get('progress_m', 0.0):.0f} cm"
    slip = judgement.get("slip_m")
    return f"{word}\nslid {'-' if slip is None else f'{100 * slip:.1f}'} cm"


def write_incline(records: Sequence[RunRecord], folder: Path, *, plots: bool = True) -> dict:
    """Write incline.json, incline.md, incline_runs.csv and incline.png into ``folder``; return the summary."""
    summary = incline_summary(records)
    atomic_write_json(folder / "incline.json", summary)
    atomic_write_text(folder / "incline.md", incline_markdown(summary))
    atomic_write_text(folder / "incline_runs.csv", records_csv(records))
    if plots:
        from weaver_sandbox.viz.incline import plot_incline

        plot_incline(summary, folder / "incline.png")
    return summary
