"""Figures of runs and comparisons (the paper's figs. 12-13 and diagnostics), saved as PNG.

Every function takes time series as in ``runner.RunResult.series`` (ARCHITECTURE.md) and draws on its
own :class:`matplotlib.figure.Figure` (no pyplot, so no global state and nothing left open). Without a
path (``path=None``, as in a notebook) it returns that Figure (Jupyter shows it inline); with a path it
writes the PNG atomically (a temporary file renamed into place) and returns the path
(:func:`weaver_sandbox.viz.output.figure_or_png`, the one step every plot function of ``viz`` ends with).
Angles are drawn in degrees, lengths in cm where they are small, everything labelled with units.

Runs of several controllers are passed as ``groups``: a mapping of controller label to a sequence
of runs (series mappings), e.g. ``{"position": [run1, run2], "impedance + inclination": runs}``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.figure import Figure

from weaver_sandbox.core import metrics as mt
from weaver_sandbox.core.robot import JOINT_NAMES, WEAVER, WeaverParams
from weaver_sandbox.viz.output import PathLike, figure_or_png

Series = Mapping[str, np.ndarray]
Groups = Mapping[str, Sequence[Series]]

#: The ten colours (RGB, 0..1) of the tab10 colormap.
_COLORS = tuple(matplotlib.colors.to_rgb(c) for c in matplotlib.color_sequences["tab10"])
_SEGMENT_SHADES = ("#f2f2f2", "#e0e0e0")


def series_color(i: int) -> tuple[float, float, float]:
    """The colour (RGB, 0..1) of the ``i``-th controller, leg or run in every figure (tab10, cycled)."""
    return _COLORS[i % len(_COLORS)]


def _attitude(run: Series, source: str) -> tuple[np.ndarray, np.ndarray]:
    """Roll and pitch in rad from the ground truth (``"true"``) or the IMU (``"imu"``)."""
    if source == "imu":
        return np.asarray(run["imu_roll_rad"]), np.asarray(run["imu_pitch_rad"])
    if source == "true":
        rpy = np.asarray(run["body_rpy_rad"])
        return rpy[:, 0], rpy[:, 1]
    raise ValueError(f"source must be 'true' or 'imu', not {source!r}")


def _run_label(label: str, i: int, n: int) -> str | None:
    """Legend entry once per group ("label (n runs)"), none for the group's other runs."""
    if i:
        return None
    return label if n == 1 else f"{label} ({n} runs)"


# --- body attitude -------------------------------------------------------------------------------


#: Line styles cycled over groups, so groups stay apart in grey-scale print too.
LINE_STYLES = ("-", "--", "-.", ":")


def plot_roll_pitch(groups: Groups, path: PathLike | None = None, *, source: str = "true",
                    title: str | None = None) -> Figure | Path:
    """Roll and pitch over time, deg, one colour and line style per group (a controller, or one named
    run), every run a line, each group in the legend.

    ``source``: ``"true"`` (simulated ground truth ``body_rpy_rad``) or ``"imu"`` (what the IMU
    reported).
    """
    fig = Figure(figsize=(10, 6), layout="constrained")
    ax_r, ax_p = fig.subplots(2, 1, sharex=True)
    for g, (label, runs) in enumerate(groups.items()):
        for i, run in enumerate(runs):
            roll, pitch = _attitude(run, source)
            t = np.asarray(run["t_s"])
            alpha = 0.9 if len(runs) == 1 else 0.5
            style = {"color": series_color(g), "ls": LINE_STYLES[g % len(LINE_STYLES)], "lw": 1, "alpha": alpha}
            ax_r.plot(t, np.degrees(roll), label=_run_label(label, i, len(runs)), **style)
            ax_p.plot(t, np.degrees(pitch), **style)
    ax_r.set_ylabel("roll (deg)")
    ax_p.set_ylabel("pitch (deg)")
    ax_p.set_xlabel("time (s)")
    for ax in (ax_r, ax_p):
        ax.axhline(0.0, color="k", lw=0.5)
        ax.grid(alpha=0.3)
    ax_r.legend(loc="upper right", fontsize="small")
    fig.suptitle(title or f"Body roll and pitch over time ({'IMU' if source == 'imu' else 'ground truth'})")
    return figure_or_png(fig, path)


def angle_rate_rad_s(t_s, angle_rad) -> np.ndarray:
    """Time derivative of an angle series, rad/s (central differences, ``numpy.gradient``)."""
    return np.gradient(np.asarray(angle_rad, dtype=float), np.asarray(t_s, dtype=float))


def plot_phase_planes(groups: Groups, path: PathLike | None = None, *,
                      segments: Mapping[str, Sequence[float]] | None = None, source: str = "true",
                      title: str | None = None) -> Figure | Path:
    """Phase planes of roll and pitch like fig. 13: angle (deg) against its rate (deg/s).

    One column for roll, one for pitch; one row per testbed segment in ``segments`` (name ->
    ``(x0, x1)`` of the body's world x0 in m; ``None``: the whole run). The rate is the time
    derivative of the angle. A controller whose cycles stay near the origin stabilises the body.
    """
    rows = dict(segments) if segments else {"whole run": None}
    fig = Figure(figsize=(10, 4.2 * len(rows)), layout="constrained")
    axes = np.atleast_2d(fig.subplots(len(rows), 2, squeeze=False))
    for r, (seg_name, x_range) in enumerate(rows.items()):
        for g, (label, runs) in enumerate(groups.items()):
            for i, run in enumerate(runs):
                t = np.asarray(run["t_s"])
                mask = mt.tick_mask(t, run["body_pos_m"], x_range=x_range)
                for c, angle in enumerate(_attitude(run, source)):
                    rate = angle_rate_rad_s(t, angle)
                    ax = axes[r, c]
                    ax.plot(np.degrees(np.where(mask, angle, np.nan)), np.degrees(np.where(mask, rate, np.nan)),
                            color=series_color(g), ls=LINE_STYLES[g % len(LINE_STYLES)], lw=0.8, alpha=0.7,
                            label=_run_label(label, i, len(runs)))
        for c, name in enumerate(("roll", "pitch")):
            ax = axes[r, c]
            ax.axhline(0.0, color="k", lw=0.5)
            ax.axvline(0.0, color="k", lw=0.5)
            ax.grid(alpha=0.3)
            ax.set_xlabel(f"{name} (deg)")
            ax.set_ylabel(f"{name} rate (deg/s)")
            where = "" if x_range is None else f" -- segment {seg_name}, x = {x_range[0]:g}..{x_range[1]:g} m"
            ax.set_title(f"{name.capitalize()} phase plane{where}")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    if handles:  # one legend for all panels, below them, so it hides no cycle
        fig.legend(handles, labels, loc="outside lower center", fontsize="small", ncols=min(2, len(handles)))
    fig.suptitle(title or "Limit cycles of roll and pitch in the phase plane")
    return figure_or_png(fig, path)


# --- testbed: CoT and roughness along x (fig. 12) ------------------------------------------------


def _run_cot_along_x(run: Series, edges: np.ndarray, params: WeaverParams, electronics_power_w: float):
    heading = mt.start_heading_rad(run["body_rpy_rad"]) if "body_rpy_rad" in run else 0.0
    power = mt.total_power_w(run["servo_power_w"], electronics_power_w)
    return mt.cot_along_x(run["t_s"], power, run["body_pos_m"], edges, mass_kg=params.mass_kg,
                          heading_rad=heading)


def _run_ra_along_x(run: Series, edges: np.ndarray) -> np.ndarray:
    roll = run.get("imu_roll_rad")
    pitch = run.get("imu_pitch_rad")
    ra = mt.roughness_ra_m(run["foot_body_fk_m"], run.get("contact"), roll, pitch)
    return mt.roughness_along_x(ra, np.asarray(run["body_pos_m"])[:, 0], edges)


def _finite_mean_std(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-column mean and std over the finite entries (a stuck run's inf is left out), nan if none."""
    finite = np.isfinite(rows)
    n = finite.sum(axis=0)
    x = np.where(finite, rows, 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(n > 0, x.sum(axis=0) / n, np.nan)
        var = np.where(n > 0, (np.where(finite, rows - mean, 0.0) ** 2).sum(axis=0) / n, np.nan)
    return mean, np.sqrt(var)


def _shade_segments(ax, segments: Mapping[str, Sequence[float]] | None) -> None:
    for k, (name, (x0, x1)) in enumerate((segments or {}).items()):
        ax.axvspan(x0, x1, color=_SEGMENT_SHADES[k % 2], zorder=0)
        ax.text(0.5 * (x0 + x1), 0.98, name, transform=ax.get_xaxis_transform(), ha="center", va="top",
                fontsize="large", fontweight="bold", color="0.35")


def plot_testbed_cot(groups: Groups, path: PathLike | None = None, *, bin_edges_m, band: str | None = None,
                     segments: Mapping[str, Sequence[float]] | None = None, params: WeaverParams = WEAVER,
                     electronics_power_w: float = mt.ELECTRONICS_POWER_W, cot_max: float | None = None,
                     title: str | None = None) -> Figure | Path:
    """CoT and roughness R_a along the testbed like fig. 12.

    CoT per bin of the body's world x0 (``bin_edges_m``, m) from :func:`metrics.cot_along_x`, with the
    servo power plus ``electronics_power_w``. The ``band`` controller (default: the first group) is
    drawn as the mean over its runs with a +-1 std band (a run's infinite bin is left out of the
    mean); every run of the other groups is its own line. Bins where a run made no progress (stuck,
    CoT -> inf) are drawn at the top of the axis (``cot_max``, default 1.3 x the largest finite value)
    with a triangle marker. R_a (cm, second axis, green) is the bin mean of the band runs' R_a.
    ``segments``: name -> ``(x0, x1)`` in m, shaded and labelled.
    """
    edges = np.asarray(bin_edges_m, dtype=float)
    centres = 0.5 * (edges[:-1] + edges[1:])
    band = band if band is not None else next(iter(groups))
    cots = {label: np.array([_run_cot_along_x(r, edges, params, electronics_power_w) for r in runs])
            for label, runs in groups.items()}
    finite = np.concatenate([c[np.isfinite(c)] for c in cots.values()] + [np.ones(1)])
    top = cot_max if cot_max is not None else 1.3 * float(finite.max())

    fig = Figure(figsize=(11, 5.5), layout="constrained")
    ax = fig.subplots()
    _shade_segments(ax, segments)
    _draw_cot_lines(ax, centres, cots, band, top)
    ax.set_ylim(0.0, top * 1.05)
    ax.set_xlim(edges[0], edges[-1])
    ax.set_xlabel("position along the testbed x0 (m)")
    ax.set_ylabel("cost of transport CoT = P / (m g v) (-)")
    ax.grid(alpha=0.3)
    h2, l2 = _draw_roughness(ax, groups[band], edges, centres, band)
    h1, l1 = ax.get_legend_handles_labels()
    fig.legend(h1 + h2, l1 + l2, loc="outside lower center", ncol=3, fontsize="small")
    ax.set_title(title or "Cost of transport and proprioceptive roughness along the testbed")
    return figure_or_png(fig, path)


def _draw_cot_lines(ax, centres: np.ndarray, cots: Mapping[str, np.ndarray], band: str, top: float) -> None:
    """The band controller's mean +-1 std, every other run as a line (inf bins at ``top``, with a triangle)."""
    mean, std = _finite_mean_std(cots[band])
    n_band = len(cots[band])
    ax.fill_between(centres, mean - std, mean + std, color="0.6", alpha=0.5, lw=0, label=f"{band}: +-1 std")
    ax.plot(centres, mean, color="k", lw=2, label=f"{band}: mean of {n_band} run{'s' * (n_band != 1)}")
    g = 0
    for label, rows in cots.items():
        if label == band:
            continue
        for i, row in enumerate(rows):
            color = series_color(g)
            g += 1
            name = f"{label} run {i + 1}" if len(rows) > 1 else label
            ax.plot(centres, np.where(np.isinf(row), top, row), color=color, lw=1.5, label=name)
            stuck = np.isinf(row)
            if stuck.any():
                ax.plot(centres[stuck], np.full(stuck.sum(), top), "^", color=color, ms=8,
                        label=f"{name}: no progress (CoT -> inf)")


def _draw_roughness(ax, runs: Sequence[Series], edges: np.ndarray, centres: np.ndarray, band: str):
    """R_a (cm) of the band runs on a second axis; its legend handles and labels (empty without FK feet)."""
    if not all("foot_body_fk_m" in r for r in runs):
        return [], []
    ra = np.array([_run_ra_along_x(r, edges) for r in runs])
    ra_mean, _ = _finite_mean_std(ra)
    ax2 = ax.twinx()
    ax2.plot(centres, 100.0 * ra_mean, color="tab:green", lw=2, label=f"R_a ({band})")
    ax2.set_ylabel("roughness estimate R_a (cm)", color="tab:green")
    ax2.tick_params(axis="y", colors="tab:green")
    ax2.set_ylim(bottom=0.0)
    return ax2.get_legend_handles_labels()


# --- legs: feet and torques ----------------------------------------------------------------------


def plot_foot_trajectories(series: Series, path: PathLike | None = None, *, legs: Sequence[int] | None = None,
                           t_range=None, params: WeaverParams = WEAVER, title: str | None = None) -> Figure | Path:
    """Foot tips in the body frame 1 from FK (``foot_body_fk_m``): side view x1-z1 and top view x1-y1, cm.

    One colour per leg (paper numbers 1..6 in ``legs``, default all); stance ticks (``contact``) as
    dots, swing as a thin line. ``t_range = (t0, t1)`` in s selects a part of the run.
    """
    t = np.asarray(series["t_s"])
    p = 100.0 * np.asarray(series["foot_body_fk_m"])
    contact = np.asarray(series["contact"], dtype=bool) if "contact" in series else np.zeros(p.shape[:2], bool)
    sel = np.ones(t.shape, bool) if t_range is None else (t >= t_range[0]) & (t <= t_range[1])
    legs = list(legs) if legs is not None else [m.index for m in params.legs]
    fig = Figure(figsize=(12, 5.5), layout="constrained")
    ax_side, ax_top = fig.subplots(1, 2)
    for leg in legs:
        li, color = leg - 1, series_color(leg - 1)
        name = f"leg {leg} ({params.legs[li].name.replace('_', ' ')})"
        x, y, z, st = p[sel, li, 0], p[sel, li, 1], p[sel, li, 2], contact[sel, li]
        for ax, (u, w) in ((ax_side, (x, z)), (ax_top, (x, y))):
            ax.plot(np.where(st, np.nan, u), np.where(st, np.nan, w), color=color, lw=0.7, alpha=0.6, label=name)
            ax.plot(u[st], w[st], ".", color=color, ms=3)
    ax_top.plot([], [], "-", color="0.4", lw=0.7, label="swing (line)")
    ax_top.plot([], [], ".", color="0.4", ms=5, label="stance (dots)")
    ax_side.set_xlabel("x1 forward (cm)")
    ax_side.set_ylabel("z1 up (cm)")
    ax_side.set_title("Side view (x1-z1)")
    ax_top.set_xlabel("x1 forward (cm)")
    ax_top.set_ylabel("y1 left (cm)")
    ax_top.set_title("Top view (x1-y1)")
    ax_top.set_aspect("equal", adjustable="datalim")
    for ax in (ax_side, ax_top):
        ax.grid(alpha=0.3)
    ax_top.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize="small")
    fig.suptitle(title or "Foot tip trajectories in the body frame (FK of measured joints): dots stance, "
                          "lines swing")
    return figure_or_png(fig, path)


def plot_joint_torques(series: Series, path: PathLike | None = None, *, params: WeaverParams = WEAVER,
                       key: str = "torque_true_nm", title: str | None = None) -> Figure | Path:
    """Joint torques over time, Nm, one panel per joint type (all six legs), against +-stall torque.

    ``key``: ``"torque_true_nm"`` (applied in the simulation) or ``"torque_est_nm"`` (k_C I estimate).
    Dashed red lines: +-stall torque of the joint's servo at 14.8 V; each panel names the share of
    samples at or above 98 % of it (:func:`metrics.torque_limit_hits`).
    """
    t = np.asarray(series["t_s"])
    tau = np.asarray(series[key])
    stall = mt.stall_torque_nm(params)
    hits = mt.torque_limit_hits(tau, params)
    fig = Figure(figsize=(11, 11), layout="constrained")
    axes = fig.subplots(len(JOINT_NAMES), 1, sharex=True)
    for j, (ax, joint) in enumerate(zip(axes, JOINT_NAMES, strict=True)):
        for li, mount in enumerate(params.legs):
            ax.plot(t, tau[:, li, j], color=series_color(li), lw=0.8, label=f"leg {mount.index}")
        for sign in (1.0, -1.0):
            ax.axhline(sign * stall[j], color="red", ls="--", lw=1.2,
                       label=f"+-stall {params.joint_servos[j]} ({stall[j]:g} Nm)" if sign > 0 else None)
        ax.set_ylim(-1.15 * stall[j], 1.15 * stall[j])
        ax.set_ylabel(f"{joint} (Nm)")
        ax.set_title(f"{joint} ({params.joint_servos[j]}): {100 * hits[:, :, j].mean():.1f} % of samples at the "
                     f"limit", fontsize="medium", loc="left")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right", ncol=7, fontsize="small")
    axes[-1].set_xlabel("time (s)")
    what = "applied" if key == "torque_true_nm" else "estimated from current (k_C I)"
    fig.suptitle(title or f"Joint torques ({what}) against the servos' stall torque")
    return figure_or_png(fig, path)


# --- controller comparison -----------------------------------------------------------------------

_METRIC_LABELS = {
    "mean_power_w": "mean power (W)",
    "mean_velocity_mps": "mean velocity (m/s)",
    "cot": "cost of transport (-)",
    "roll_var_rad2": "roll variance (rad^2)",
    "pitch_var_rad2": "pitch variance (rad^2)",
    "roughness_ra_m": "roughness R_a (m)",
    "nesm_mean_m": "mean NESM (m)",
    "torque_limit_hit_fraction": "share at torque limit (-)",
    "foot_slip_m": "slip per stance (m)",
    "distance_m": "distance (m)",
}


def _values(summaries: Sequence[Mapping], metric: str) -> tuple[np.ndarray, int]:
    """Finite values of one metric over runs and the number of runs where it was inf ("inf")."""
    raw = [s.get(metric) for s in summaries]
    vals = np.array([float(v) for v in raw if v is not None], dtype=float)
    return vals[np.isfinite(vals)], int(np.isinf(vals).sum())


def _once(seen: set, label: str) -> str | None:
    """``label`` the first time it is asked for, then None (one legend entry per kind)."""
    if label in seen:
        return None
    seen.add(label)
    return label


def plot_metric_comparison(summaries: Mapping[str, Sequence[Mapping]], path: PathLike | None = None, *,
                           metrics: Sequence[str] = ("mean_power_w", "mean_velocity_mps", "cot"),
                           paper: Mapping[str, Mapping[str, Sequence[float]]] | None = None,
                           title: str | None = None) -> Figure | Path:
    """Controllers' metrics side by side: mean +- std over runs, optionally the paper's numbers beside.

    ``summaries``: controller -> sequence of :func:`metrics.summarize` dicts (one per run).
    ``paper``: controller -> metric -> ``(mean, std)`` from the paper (e.g. table IV), drawn as open
    diamonds. A run whose value is ``"inf"`` (no progress) is left out of the mean and counted in the
    tick label.
    """
    names = list(summaries)
    fig = Figure(figsize=(4.2 * len(metrics), 4.8), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(metrics), squeeze=False)[0])
    x = np.arange(len(names))
    for ax, metric in zip(axes, metrics, strict=True):
        ticks: list[str] = []
        labelled: set[str] = set()
        for k, name in enumerate(names):
            vals, n_inf = _values(summaries[name], metric)
            n = len(summaries[name])
            if vals.size:
                ax.errorbar(x[k] - 0.12, vals.mean(), yerr=vals.std(), fmt="o", color=series_color(k), capsize=5,
                            ms=8, label=_once(labelled, "sandbox (mean +- std)"))
                ax.plot(np.full(vals.size, x[k] - 0.12), vals, ".", color=series_color(k), alpha=0.35)
            ref = (paper or {}).get(name, {}).get(metric)
            if ref is not None:
                ax.errorbar(x[k] + 0.12, ref[0], yerr=ref[1] if len(ref) > 1 else None, fmt="D", mfc="none",
                            color=series_color(k), capsize=5, ms=8, label=_once(labelled, "paper"))
            ticks.append(f"{name}\n(n={n}{f', {n_inf} inf' if n_inf else ''})")
        ax.set_xticks(x, ticks, fontsize="small")
        ax.set_xlim(-0.6, len(names) - 0.4)
        ax.set_ylabel(_METRIC_LABELS.get(metric, metric))
        name = _METRIC_LABELS.get(metric, metric).split(" (")[0]
        ax.set_title(name[:1].upper() + name[1:])  # not str.capitalize(): keep "NESM", "R_a"
        ax.grid(alpha=0.3, axis="y")
        if ax.get_ylim()[0] > 0:  # all values positive: the axis starts at zero, so sizes compare by eye
            ax.set_ylim(bottom=0.0)
        if paper:
            ax.legend(fontsize="small")
    fig.suptitle(title or "Controller comparison" + (" -- sandbox vs paper" if paper else ""))
    return figure_or_png(fig, path)
