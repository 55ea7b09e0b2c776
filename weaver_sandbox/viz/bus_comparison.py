"""The figure of :mod:`weaver_sandbox.studies.bus_comparison`: body path and femur tracking error of the
direct and the through-the-bus run over simulated time (m, deg, s)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from weaver_sandbox.studies.bus_comparison import RunRecord
from weaver_sandbox.viz.output import PathLike, figure_or_png


def plot_comparison(direct: RunRecord, bus: RunRecord, summary: dict, path: PathLike | None = None) -> Figure | Path:
    """Body height and forward position over time, and the tracking error of one femur joint, both runs.
    The Figure without ``path`` (a notebook shows it), else the PNG's Path."""
    fig = Figure(figsize=(9, 9), layout="tight")
    axes = fig.subplots(3, 1, sharex=True)
    for run, style in ((direct, "-"), (bus, "--")):
        s = run.series
        axes[0].plot(s["t_s"], s["body_pos_m"][:, 0], style, label=run.name)
        axes[1].plot(s["t_s"], s["body_pos_m"][:, 2], style, label=run.name)
        axes[2].plot(s["t_s"], np.degrees(s["q_goal_rad"][:, 0, 2] - s["q_rad"][:, 0, 2]), style, lw=0.8,
                     label=run.name)
    d, b = summary["direct"], summary["bus"]
    title = (f"slope climb, impedance + inclination: bus / direct rise {summary['rise_ratio']:.2f}, "
             f"largest path gap {summary['max_path_gap_m']:.3f} m")
    axes[0].set(ylabel="body x (m)", title=title)
    axes[1].set(ylabel="body z (m)")
    axes[2].set(xlabel="simulated time (s)", ylabel="front-left femur goal - present (deg)",
                title=f"tracking RMS, all joints: direct {d['tracking_rms_deg']:.2f} deg, bus "
                      f"{b['tracking_rms_deg']:.2f} deg; bus ticks {b['tick_rate_hz']:.1f} Hz (sim time)")
    for ax in axes:
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    return figure_or_png(fig, path, dpi=110)
