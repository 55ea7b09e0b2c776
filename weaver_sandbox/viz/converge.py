"""Figures of the convergence study: per swept axis, every metric relative to the reference (1140 Hz,
50 iterations, Bullet's contact defaults) against the parameter, with the 3 % band (grey) and each
metric's run-to-run spread (error bar at the reference); and a summary of every setting's worst
difference beside its measured speed-up."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from weaver_sandbox.sim.engine import REFERENCE_PHYSICS_RATE_HZ
from weaver_sandbox.studies.converge.grid import REFERENCE

#: The reference's value on each swept axis, and the axis label.
AXES = {"physics_rate_hz": (REFERENCE_PHYSICS_RATE_HZ, "physics rate (Hz); control stays 38 Hz"),
        "solver_iterations": (50.0, "Bullet solver iterations"),
        "contact_erp": (0.08, "Bullet contactERP"),
        "global_cfm": (0.0, "Bullet globalCFM")}


def _points(a: Mapping, axis: str, case: str, metric: str) -> tuple[list[float], list[float]]:
    ref_x = AXES[axis][0]
    pts = [(ref_x, 0.0)]
    for row in a["settings"]:
        if row["axis"] == axis:
            c = row["metrics"].get(case, {}).get(metric, {})
            if c.get("rel") is not None and not isinstance(c["rel"], str):
                pts.append((row["value"], 100.0 * c["rel"]))
    pts.sort()
    return [p[0] for p in pts], [p[1] for p in pts]


def _ylim(ax, band: float) -> tuple[float, float]:
    """Limits that show every plotted point and the band, at most +-150 % (a spread bar may be cut)."""
    ys = [abs(y) for line in ax.get_lines() for y in line.get_ydata()]
    top = min(150.0, max([2.0 * band, *ys]) * 1.15)
    return -top, top


def _verdict_note(a: Mapping, axis: str) -> str:
    changed = [f"{row['name']}: {case}" for row in a["settings"] if row["axis"] == axis
               for case, v in row["verdicts"].items() if not v["holds"]]
    changed += [f"{row['name']}: {case} ended {s['value']} (ref {s['ref']})" for row in a["settings"]
                if row["axis"] == axis for case, s in row["statuses"].items() if not s["holds"]]
    return "verdicts and statuses unchanged" if not changed else "changed: " + "; ".join(changed[:4])


def plot_axis(a: Mapping, axis: str, path: Path) -> Path | None:
    """One panel per measured case, one line per metric; None if the study did not sweep ``axis``."""
    from matplotlib.figure import Figure

    if not any(r["axis"] == axis for r in a["settings"]):
        return None
    ref = next(r for r in a["settings"] if r["axis"] == REFERENCE)
    case_names = list(ref["metrics"])
    fig = Figure(figsize=(3.2 * len(case_names), 3.4))
    axes = fig.subplots(1, len(case_names), squeeze=False)
    band = 100.0 * a["tolerance"]
    for ax, case in zip(axes[0], case_names, strict=True):
        ax.axhspan(-band, band, color="0.88", zorder=0)
        for metric in ref["metrics"][case]:
            xs, ys = _points(a, axis, case, metric)
            line, = ax.plot(xs, ys, "o-", ms=3, label=metric)
            spread = a["spread"].get(case, {}).get(metric, {})
            if spread.get("mean") and spread.get("std") is not None:
                ax.errorbar([AXES[axis][0]], [0.0], yerr=[100.0 * spread["std"] / abs(spread["mean"])],
                            color=line.get_color(), capsize=3, lw=1)
        ax.set_ylim(*_ylim(ax, band))
        ax.set_title(case + (" (points of 100 %)" if case == "testbed_S" else ""), fontsize=9)
        ax.set_xlabel(AXES[axis][1], fontsize=8)
        ax.ticklabel_format(axis="x", style="sci", scilimits=(-3, 5))
        ax.legend(fontsize=6)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("difference to reference (%)")
    axes[0][0].set_ylim(*_ylim(axes[0][0], band))
    fig.suptitle(f"{axis}: grey = +-{band:g} %, bars = run-to-run spread (std); {_verdict_note(a, axis)}",
                 fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path


def plot_summary(a: Mapping, path: Path) -> Path:
    """Per setting: worst |difference| over all metrics (bar, green if the setting holds) and speed-up."""
    from matplotlib.figure import Figure

    rows = [r for r in a["settings"] if r["axis"] != REFERENCE]
    fig = Figure(figsize=(7.5, 0.35 * len(rows) + 1.4))
    ax = fig.subplots()
    names = [r["name"] for r in rows]
    worst = [100.0 * (r["worst_rel"] or 0.0) for r in rows]
    ax.barh(names, worst, color=["tab:green" if r["holds"] else "tab:red" for r in rows])
    ax.axvline(100.0 * a["tolerance"], color="k", ls="--", lw=1)
    for k, r in enumerate(rows):
        sp = r.get("speedup")
        ax.text(worst[k], k, f"  x{sp:.2f}" if sp else "", va="center", fontsize=7)
    ax.invert_yaxis()
    ax.set_xlabel("worst |difference to reference| over all metrics (%); dashed = 3 %; label = wall speed-up")
    fast = (a.get("fast") or {}).get("setting")
    ax.set_title(f"green = every metric within 3 % or the spread, verdicts unchanged; fast = {fast}", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path


def write_figures(a: Mapping, folder: Path) -> dict[str, str]:
    """Every figure into ``folder``; returns name -> file name."""
    out = {}
    for axis in AXES:
        p = plot_axis(a, axis, folder / f"converge_{axis}.png")
        if p is not None:
            out[axis] = p.name
    out["summary"] = plot_summary(a, folder / "converge_summary.png").name
    return out
