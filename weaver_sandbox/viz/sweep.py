"""Figures of a sweep: the plot metric (mean over seeds) as a heat map, scatter, line or bars over the
swept keys, one figure per base scenario and combination of the other swept keys."""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from weaver_sandbox.studies.sweep.design import Sweep, yaml_scalar

#: Most plots one sweep writes (one per base scenario and combination of the other swept keys).
MAX_PLOTS = 24


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _label(key: str) -> str:
    return key.removeprefix("controller.leg_params.").removeprefix("controller.")


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.=-]+", "_", text).strip("_")[:120]


def plot_sweep(sweep: Sweep, summary: Sequence[Mapping], out: Path) -> list[Path]:
    """Figures of the plot metric: a heat map over (x, y) when two numeric keys are swept on a grid
    (a scatter when they are sampled), a line over x for one numeric key, bars otherwise; one figure
    per base scenario and combination of the remaining swept keys (at most :data:`MAX_PLOTS`)."""
    s = sweep.spec
    metric = s.plot.metric or s.metrics[0]
    keys = s.swept_keys
    numeric = [k for k in keys if all(_is_number(p["params"].get(k)) for p in summary)]
    x: str | None
    if s.plot.x is not None:  # as asked (a line over x when no y is given)
        x, y = s.plot.x, s.plot.y
    else:  # the first two numeric swept keys
        cand = [k for k in numeric if k != s.plot.y]
        x = cand[0] if cand else None
        y = s.plot.y or (cand[1] if len(cand) > 1 else None)
    rest = [k for k in keys if k not in (x, y)]
    groups: dict[tuple, list[Mapping]] = {}
    for p in summary:
        groups.setdefault((p["base"], *(yaml_scalar(p["params"].get(k)) for k in rest)), []).append(p)
    paths: list[Path] = []
    if x is None:  # nothing numeric: one bar chart per base over the swept combinations
        by_base: dict[str, list[Mapping]] = {}
        for p in summary:
            by_base.setdefault(p["base"], []).append(p)
        for base, pts in list(by_base.items())[:MAX_PLOTS]:
            paths.append(_bars(pts, keys, metric, out / _slug(f"{metric}_{base}.png"), f"{sweep.name}: {base}"))
        return paths
    for gkey, pts in list(groups.items())[:MAX_PLOTS]:
        base, others = gkey[0], gkey[1:]
        title = f"{sweep.name}: {base}" + "".join(f", {_label(k)}={v}" for k, v in zip(rest, others, strict=True))
        name = _slug("_".join([metric, base, *(f"{_label(k)}={v}" for k, v in zip(rest, others, strict=True))]))
        n_x = len({yaml_scalar(p["params"][x]) for p in pts})
        n_y = len({yaml_scalar(p["params"][y]) for p in pts}) if y is not None else 0
        if y is None:
            paths.append(_line(pts, x, metric, out / f"{name}.png", title) if x in numeric
                         else _bars(pts, [x], metric, out / f"{name}.png", title))
        elif n_x <= 40 and n_y <= 40 and (x in s.grid and y in s.grid or not {x, y} <= set(numeric)):
            paths.append(_heatmap(pts, x, y, metric, out / f"{name}.png", title))
        elif {x, y} <= set(numeric):
            paths.append(_scatter(pts, x, y, metric, out / f"{name}.png", title))
        else:
            paths.append(_bars(pts, [x, y], metric, out / f"{name}.png", title))
    return paths


def _figure():
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 4.8))
    return fig, fig.add_subplot()


def _heatmap(points, x, y, metric, path, title) -> Path:
    from weaver_sandbox.viz.output import save_figure

    xs, ys = _axis_values([p["params"][x] for p in points]), _axis_values([p["params"][y] for p in points])
    grid = np.full((len(ys), len(xs)), np.nan)
    counts = np.zeros_like(grid, dtype=int)
    for p in points:
        i, j = ys.index(yaml_scalar(p["params"][y])), xs.index(yaml_scalar(p["params"][x]))
        grid[i, j] = p[metric]["mean"]
        counts[i, j] = p[metric]["n"]
    fig, ax = _figure()
    im = ax.imshow(np.ma.masked_invalid(grid), origin="lower", aspect="auto", cmap="viridis")
    fig.colorbar(im, ax=ax, label=f"{metric} (mean over seeds)")
    ax.set_xticks(range(len(xs)), xs)
    ax.set_yticks(range(len(ys)), ys)
    ax.set_xlabel(_label(x))
    ax.set_ylabel(_label(y))
    finite = grid[np.isfinite(grid)]
    mid = float(np.mean([finite.min(), finite.max()])) if finite.size else 0.0
    for i in range(len(ys)):
        for j in range(len(xs)):
            text = f"{grid[i, j]:.3g}\nn={counts[i, j]}" if np.isfinite(grid[i, j]) else "no value"
            ax.text(j, i, text, ha="center", va="center", fontsize=7,
                    color="black" if np.isfinite(grid[i, j]) and grid[i, j] > mid else "white")
    ax.set_title(title, fontsize=9)
    return save_figure(fig, path)


def _axis_values(values) -> list[str]:
    """Distinct values as tick labels: sorted if all numbers, else in order of appearance."""
    if all(_is_number(v) for v in values):
        values = sorted(set(values))
    return list(dict.fromkeys(yaml_scalar(v) for v in values))


def _scatter(points, x, y, metric, path, title) -> Path:
    from weaver_sandbox.viz.output import save_figure

    fig, ax = _figure()
    xs = [p["params"][x] for p in points]
    ys = [p["params"][y] for p in points]
    cs = [p[metric]["mean"] for p in points]
    sc = ax.scatter(xs, ys, c=cs, cmap="viridis", plotnonfinite=True)
    fig.colorbar(sc, ax=ax, label=f"{metric} (mean over seeds)")
    ax.set_xlabel(_label(x))
    ax.set_ylabel(_label(y))
    ax.set_title(title, fontsize=9)
    return save_figure(fig, path)


def _line(points, x, metric, path, title) -> Path:
    from weaver_sandbox.viz.output import save_figure

    pts = sorted(points, key=lambda p: p["params"][x])
    fig, ax = _figure()
    ax.errorbar([p["params"][x] for p in pts], [p[metric]["mean"] for p in pts],
                yerr=[0.0 if math.isnan(p[metric]["std"]) else p[metric]["std"] for p in pts], marker="o", capsize=3)
    ax.set_xlabel(_label(x))
    ax.set_ylabel(f"{metric} (mean +- std over seeds)")
    ax.grid(alpha=0.3)
    ax.set_title(title, fontsize=9)
    return save_figure(fig, path)


def _bars(points, keys, metric, path, title) -> Path:
    from weaver_sandbox.viz.output import save_figure

    fig, ax = _figure()
    labels = [", ".join(f"{_label(k)}={yaml_scalar(p['params'].get(k))}" for k in keys) or "all" for p in points]
    ax.bar(range(len(points)), [p[metric]["mean"] for p in points],
           yerr=[0.0 if math.isnan(p[metric]["std"]) else p[metric]["std"] for p in points], capsize=3)
    ax.set_xticks(range(len(points)), labels, rotation=30, ha="right", fontsize=7)
    ax.set_ylabel(f"{metric} (mean +- std over seeds)")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    return save_figure(fig, path)
