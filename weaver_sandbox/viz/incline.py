"""The incline-limits figure (incline.png of :func:`weaver_sandbox.studies.experiments.incline_report.write_incline`):
success / failure per angle and controller, the climb achieved and the body slip. Angles in degrees, lengths in cm."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from weaver_sandbox.studies.experiments.incline import STATIC_MAX_SLIP_M, WALK_MIN_PROGRESS_M
from weaver_sandbox.studies.experiments.incline_report import point_label
from weaver_sandbox.viz.output import PathLike, figure_or_png
from weaver_sandbox.viz.plots import series_color


def plot_incline(summary: Mapping, path: PathLike | None = None) -> Figure | Path:
    """Success (filled circle) / failure (cross) per angle and controller, for walking and standing, with
    the climb achieved (walking) and the body slip (standing) below."""
    labels = list(summary["controllers"])
    fig = Figure(figsize=(12, 7.5), layout="constrained")
    axes = fig.subplots(2, 2, sharex="col", height_ratios=(1, 1.3))
    for col, kind in enumerate(("walk", "static")):
        top, bottom = axes[0, col], axes[1, col]
        for k, label in enumerate(labels):
            angles = summary["controllers"][label].get(kind, {}).get("angles", [])
            if not angles:
                continue
            a = np.array([x["angle_deg"] for x in angles])
            ok = np.array([x["success"] for x in angles])
            top.plot(a[ok], np.full(ok.sum(), k), "o", color=series_color(k), ms=11)
            top.plot(a[~ok], np.full((~ok).sum(), k), "x", color=series_color(k), ms=11, mew=3)
            for x in angles:
                top.annotate(point_label(x, kind), (x["angle_deg"], k), textcoords="offset points", xytext=(0, -10),
                             va="top", ha="center", fontsize="x-small", color="0.3")
            key = "progress_m" if kind == "walk" else "slip_m"
            vals = np.array([np.nan if x.get(key) is None else 100.0 * x[key] for x in angles])
            width = 0.8 * (np.min(np.diff(a)) if a.size > 1 else 5.0) / max(1, len(labels))
            bottom.bar(a + (k - (len(labels) - 1) / 2) * width, vals, width=width, color=series_color(k), label=label,
                       alpha=0.85)
        top.set_yticks(range(len(labels)), labels)
        top.set_ylim(-0.7, len(labels) - 0.3)
        top.grid(alpha=0.3, axis="x")
        title = "Walking up the incline" if kind == "walk" else "Standing on the incline"
        top.set_title(f"{title}: o success, x failure")
        if kind == "walk":
            bottom.axhline(100 * WALK_MIN_PROGRESS_M, color="k", ls="--", lw=1,
                           label=f"success threshold {100 * WALK_MIN_PROGRESS_M:g} cm (if not at the goal)")
            bottom.set_ylabel("climbed on the incline (cm, horizontal)")
        else:
            bottom.axhline(100 * STATIC_MAX_SLIP_M, color="k", ls="--", lw=1,
                           label=f"failure threshold {100 * STATIC_MAX_SLIP_M:g} cm")
            bottom.set_ylabel("largest foot slip (cm)")
            bottom.set_yscale("symlog", linthresh=1.0)
        bottom.set_xlabel("incline angle (deg)")
        bottom.grid(alpha=0.3)
        bottom.legend(fontsize="small", loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2)
    fig.suptitle("Incline limits per controller")
    return figure_or_png(fig, path)
