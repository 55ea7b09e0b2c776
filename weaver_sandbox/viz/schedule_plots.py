"""The adaptive impedance's schedule along the testbed, like fig. 12: c_virt, R_a and CoT over x0.

Kept beside :mod:`weaver_sandbox.viz.plots` (whose segment shading and statistics it uses) so neither
file outgrows the project's 400 lines. Series as ``runner.RunResult.series`` (SI units, world frame);
``c_virt_n_per_m`` and ``ra_sched_m`` are the columns the recorder keeps for the ``adaptive_impedance``
plug-in. :func:`read_series_csv` reads those (and the others the plot needs) back from a run folder.
"""

from __future__ import annotations

import csv
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from weaver_sandbox.core import metrics as mt
from weaver_sandbox.core.robot import WEAVER
from weaver_sandbox.viz.output import PathLike, figure_or_png
from weaver_sandbox.viz.plots import _finite_mean_std, _shade_segments, series_color

#: The series :func:`plot_stiffness_schedule` reads.
PLOT_SERIES = ("t_s", "body_pos_m", "body_rpy_rad", "servo_power_w", "c_virt_n_per_m", "ra_sched_m")


def read_series_csv(path, names: Sequence[str] = PLOT_SERIES) -> dict[str, np.ndarray]:
    """Named series from a run's ``series.csv``: a column ``name`` as (N,), columns ``name_x``, ``name_y``,
    ... (as :func:`weaver_sandbox.io.results.flatten_series` writes them) stacked to (N, k); absent names skipped."""
    with open(path, newline="") as fh:
        header = next(csv.reader(fh))
    cols: dict[str, list[int]] = {}
    for name in names:
        if name in header:
            cols[name] = [header.index(name)]
        else:
            idx = [i for i, h in enumerate(header) if h.startswith(name + "_")]
            if idx:
                cols[name] = idx
    use = sorted({i for idx in cols.values() for i in idx})
    data = np.loadtxt(path, delimiter=",", skiprows=1, usecols=use, ndmin=2)
    where = {i: k for k, i in enumerate(use)}
    out = {}
    for name, idx in cols.items():
        block = data[:, [where[i] for i in idx]]
        out[name] = block[:, 0] if name in header else block
    return out


def _binned_rows(runs: Sequence[Mapping[str, np.ndarray]], key: str, edges: np.ndarray) -> np.ndarray:
    return np.array([mt.binned_mean(np.asarray(r[key], dtype=float), np.asarray(r["body_pos_m"])[:, 0], edges)
                     for r in runs if key in r])


def _band(ax, centres, rows: np.ndarray, scale: float, color, label: str) -> None:
    mean, std = _finite_mean_std(rows)
    ax.fill_between(centres, scale * (mean - std), scale * (mean + std), color=color, alpha=0.25, lw=0)
    ax.plot(centres, scale * mean, color=color, lw=2, label=label)


def _cot_rows(runs, edges: np.ndarray) -> np.ndarray:
    power = [mt.total_power_w(r["servo_power_w"], mt.ELECTRONICS_POWER_W) for r in runs]
    return np.array([mt.cot_along_x(r["t_s"], p, r["body_pos_m"], edges, mass_kg=WEAVER.mass_kg,
                                    heading_rad=mt.start_heading_rad(r["body_rpy_rad"])) for r, p in zip(runs, power,
                                                                                                       strict=True)])


def plot_stiffness_schedule(groups: Mapping[str, Sequence[Mapping[str, np.ndarray]]], path: PathLike | None = None,
                            *, bin_edges_m,
                            segments: Mapping[str, Sequence[float]] | None = None,
                            ra_thresholds_m: Sequence[float] = (), stiffness_bounds_n_per_m: Sequence[float] = (),
                            cot_clip: float = 5.0, title: str | None = None) -> Figure | Path:
    """c_virt (log, N/m), the schedule's R_a (mm) and CoT (-) along x0, each binned (``bin_edges_m``, m) and
    drawn as mean +- 1 std over runs; c_virt and R_a from the groups that record them, CoT of every group
    (inf bins left out; the axis ends at ``cot_clip`` x the largest group's median bin, so a stuck run's
    spike does not flatten the rest). Segments shaded, the R_a thresholds and stiffness bounds dashed."""
    edges = np.asarray(bin_edges_m, dtype=float)
    centres = 0.5 * (edges[:-1] + edges[1:])
    fig = Figure(figsize=(11, 8), layout="constrained")
    ax_c, ax_r, ax_t = fig.subplots(3, 1, sharex=True)
    for ax in (ax_c, ax_r, ax_t):
        _shade_segments(ax, segments)
        ax.grid(alpha=0.3)
    medians = []
    for k, (label, runs) in enumerate(groups.items()):
        color = series_color(k)
        if all("c_virt_n_per_m" in r for r in runs):
            _band(ax_c, centres, _binned_rows(runs, "c_virt_n_per_m", edges), 1.0, color, label)
            _band(ax_r, centres, _binned_rows(runs, "ra_sched_m", edges), 1e3, color, label)
        cot = _cot_rows(runs, edges)
        _band(ax_t, centres, cot, 1.0, color, label)
        medians.append(np.nanmedian(np.where(np.isfinite(cot), cot, np.nan)))
    for c in stiffness_bounds_n_per_m:
        ax_c.axhline(c, color="0.3", ls="--", lw=1)
    for ra in ra_thresholds_m:
        ax_r.axhline(1e3 * ra, color="0.3", ls="--", lw=1)
    ax_c.set(yscale="log", ylabel="c_virt (N/m)", title=title or "Stiffness schedule along the testbed")
    ax_r.set(ylabel="R_a seen by the schedule (mm)")
    ax_r.set_ylim(bottom=0.0)
    top = cot_clip * float(np.nanmax(medians)) if medians and np.isfinite(np.nanmax(medians)) else None
    ax_t.set(ylabel=f"CoT (-), clipped at {cot_clip:g} x median" if top else "CoT (-)",
             xlabel="position along the testbed x0 (m)", xlim=(edges[0], edges[-1]))
    ax_t.set_ylim(0.0, top)
    for ax in (ax_c, ax_t):
        ax.legend(fontsize="small", loc="upper left")
    return figure_or_png(fig, path)
