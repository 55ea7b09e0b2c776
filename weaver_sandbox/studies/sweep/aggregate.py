"""Aggregation of a sweep's finished runs: ``sweep.csv`` (one row per run), ``summary.csv`` (mean, std
and count of each metric per design point, from :func:`batch.metric_stats`) and the plots."""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path

from weaver_sandbox.io.results import atomic_write_text
from weaver_sandbox.studies.batch import metric_stats
from weaver_sandbox.studies.batch.stats import to_float
from weaver_sandbox.studies.batch.tables import csv_text
from weaver_sandbox.studies.sweep.design import Sweep, SweepRun
from weaver_sandbox.studies.sweep.records import load_records, write_written
from weaver_sandbox.viz.sweep import plot_sweep


def metric_value(record: Mapping, name: str) -> float:
    """A metric of a record as float ("inf" strings back to inf, missing/None to nan)."""
    v = to_float(record.get("metrics", {}).get(name))
    return math.nan if v is None else v


def aggregate(sweep: Sweep, out: str | os.PathLike, *, plots: bool = True) -> dict[str, Path]:
    """Write ``sweep.csv`` (one row per run of the design), ``summary.csv`` (per design point) and the
    plots from the finished runs' files; runs not finished yet are left out (``status`` empty)."""
    out = Path(out)
    records = load_records(sweep, out)
    s = sweep.spec
    keys, metrics = s.swept_keys, s.metrics
    rows: list[list[object]] = [["index", "run_id", "point", "replicate", "base", "seed", *keys, "status", *metrics,
                                 "wall_time_s"]]
    for r in sweep.runs:
        rec = records.get(r.run_id)
        vals = [metric_value(rec, m) if rec else "" for m in metrics]
        rows.append([r.index, r.run_id, r.point, r.replicate, r.base, r.seed, *(r.params.get(k) for k in keys),
                     rec["status"] if rec else "", *vals, rec.get("wall_time_s", "") if rec else ""])
    paths = {"sweep.csv": atomic_write_text(out / "sweep.csv", csv_text(rows))}
    summary = point_summary(sweep, records)
    head = ["point", "base", *keys, "n_runs", "n_done"]
    for m in metrics:
        head += [f"{m}_mean", f"{m}_std", f"{m}_n"]
    srows: list[list[object]] = [list(head)]
    for p in summary:
        row = [p["point"], p["base"], *(p["params"].get(k) for k in keys), p["n_runs"], p["n_done"]]
        for m in metrics:
            row += [p[m]["mean"], p[m]["std"], p[m]["n"]]
        srows.append(row)
    paths["summary.csv"] = atomic_write_text(out / "summary.csv", csv_text(srows))
    if plots and records:
        for path in plot_sweep(sweep, summary, out):
            paths[path.name] = path
    write_written(out, ["design.json", *paths])
    return paths


def point_summary(sweep: Sweep, records: Mapping[str, dict]) -> list[dict]:
    """Per design point: base, params, runs, finished runs and mean/std/n of each metric over the
    finished runs with a finite value (a CoT of inf -- no progress -- is counted out of ``n``; a
    mean without values and a std of fewer than two values are nan)."""
    by_point: dict[int, list[SweepRun]] = {}
    for r in sweep.runs:
        by_point.setdefault(r.point, []).append(r)
    out = []
    for point, runs in by_point.items():
        recs = [records[r.run_id] for r in runs if r.run_id in records]
        entry = {"point": point, "base": runs[0].base, "params": runs[0].params, "n_runs": len(runs),
                 "n_done": len(recs)}
        for m in sweep.spec.metrics:
            st = metric_stats(rec.get("metrics", {}).get(m) for rec in recs)
            entry[m] = {"mean": math.nan if st["mean"] is None else st["mean"],
                        "std": st["std"] if st["n"] > 1 else math.nan, "n": st["n"]}
        out.append(entry)
    return out
