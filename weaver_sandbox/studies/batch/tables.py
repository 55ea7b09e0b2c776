"""Tables of a batch: numbers and mean +- std for humans, Markdown tables, CSV text of records and
summaries (floats as ``repr``, so they read back exactly; ``None`` as an empty cell)."""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Iterable, Mapping, Sequence

from weaver_sandbox.studies.batch.run_folder import ordered_metrics
from weaver_sandbox.studies.batch.spec import RunRecord
from weaver_sandbox.studies.batch.stats import SUMMARY_METRICS, to_float


def fmt_num(value, digits: int = 4) -> str:
    """A number for tables: ``None`` -> "-", inf -> "inf", else ``digits`` significant digits."""
    v = to_float(value) if not isinstance(value, float | int) else float(value)
    if v is None or math.isnan(v):
        return "-"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return f"{v:.{digits}g}"


def fmt_stats(stats: Mapping, digits: int = 4) -> str:
    """``mean +- std`` (with ``(+k inf)`` when runs had no progress) or "-"."""
    if stats.get("mean") is None:
        return "inf" if stats.get("n_inf") else "-"
    text = f"{fmt_num(stats['mean'], digits)} +- {fmt_num(stats['std'], 2)}" if stats.get("n", 0) > 1 else \
        fmt_num(stats["mean"], digits)
    if stats.get("n_inf"):
        text += f" (+{stats['n_inf']} inf)"
    return text


def fmt_statuses(statuses: Mapping[str, int]) -> str:
    return ", ".join(f"{n} {s}" for s, n in statuses.items())


def markdown_table(header: Sequence[str], rows: Iterable[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def csv_cell(v) -> str:
    """A CSV cell: ``None`` -> empty, a float as its ``repr``, anything else as ``str``."""
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v)
    return str(v)


def csv_text(rows: Iterable[Sequence]) -> str:
    """Rows as CSV text (``\\n`` line ends, cells by :func:`csv_cell`)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    for row in rows:
        w.writerow([csv_cell(v) for v in row])
    return buf.getvalue()


def records_csv(records: Iterable[RunRecord], metrics: Sequence[str] | None = None) -> str:
    """One row per run: scenario, controller, run, seed, tag, status, message, then the metrics."""
    records = list(records)
    if metrics is None:
        keys: list[str] = []
        for r in records:
            keys += [k for k in ordered_metrics(r.metrics) if k != "status" and k not in keys]
        metrics = keys
    rows: list[list[object]] = [["scenario", "controller", "run", "seed", "tag", "status", "message", *metrics,
                                 "wall_time_s", "run_dir"]]
    rows += [[r.scenario_name, r.label, r.spec.run_index + 1, r.seed, r.spec.tag, r.status, r.message,
              *(r.metrics.get(m) for m in metrics), f"{r.wall_time_s:.2f}", r.run_dir or ""] for r in records]
    return csv_text(rows)


def summary_csv(summary: Mapping, metrics: Sequence[str] = SUMMARY_METRICS) -> str:
    """One row per scenario x controller: runs, statuses, mean and std of each metric."""
    rows: list[list] = [["scenario", "controller", "n_runs", "statuses",
                         *[f"{m}_{s}" for m in metrics for s in ("mean", "std", "n_inf")]]]
    for sc, by_label in summary.items():
        for label, s in by_label.items():
            cells = []
            for m in metrics:
                st = s["metrics"][m]
                cells += [st["mean"], st["std"], st["n_inf"]]
            rows.append([sc, label, s["n_runs"], fmt_statuses(s["statuses"]), *cells])
    return csv_text(rows)
