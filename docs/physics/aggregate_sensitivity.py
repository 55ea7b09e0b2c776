"""Aggregate the sensitivity sweeps (sweeps/sensitivity_*.yaml) into the paper's conclusions.

Usage: python docs/physics/aggregate_sensitivity.py SWEEPS_DIR  (SWEEPS_DIR/<name>/sweep.csv, one folder
per sweep, as ``weaver sweep --out SWEEPS_DIR/<name>`` writes them). Writes sensitivity.json and
sensitivity.png next to this file.

Verdicts (the criteria of ``weaver incline``, shortened runs): walking succeeds when the run completed or
reached its goal and the mean velocity is at least 0.5 m / 40 s = 0.0125 m/s (the incline command's
0.5 m climbed in its 40 s run); standing succeeds when it neither fell nor diverged and no foot's net
slip over its stance (summary ``foot_slip_max_m``) reached 2 cm.
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import numpy as np

FRICTION, GEAR = "terrain.friction", "sim.uncertainty.gear_friction_scale"
WALK_MIN_MPS = 0.5 / 40.0
STAND_MAX_SLIP_M = 0.02
OK = ("completed", "goal_reached")


def read(folder: Path) -> list[dict]:
    with open(folder / "sweep.csv") as fh:
        return list(csv.DictReader(fh))


def key(row: dict) -> tuple[float, float]:
    return float(row[FRICTION]), float(row[GEAR])


def by_point(rows: list[dict], angle: float | None = None) -> dict:
    return {key(r): r for r in rows if angle is None or float(r["terrain.angle_deg"]) == angle}


def walk_ok(r: dict) -> bool:
    return r["status"] in OK and float(r["mean_velocity_mps"]) >= WALK_MIN_MPS


def stand_ok(r: dict) -> bool:
    slip = r["foot_slip_max_m"]
    return r["status"] not in ("fell", "diverged") and slip not in ("", "None") and float(slip) < STAND_MAX_SLIP_M


def _verdicts(rows: list[dict], test) -> dict:
    """angle -> point -> verdict and the numbers behind it."""
    out = {}
    for a in sorted({float(r["terrain.angle_deg"]) for r in rows}):
        out[str(a)] = {str(p): {"ok": test(r), "status": r["status"], "slip_m": _num(r["foot_slip_max_m"]),
                                "v_mps": _num(r.get("mean_velocity_mps", "")), "nesm_min_m": _num(r["nesm_min_m"])}
                       for p, r in by_point(rows, a).items()}
    return out


def _ratio(num: dict, den: dict, points: list) -> dict:
    return {str(p): float(num[p]["cot"]) / float(den[p]["cot"]) for p in points}


def conclusions(root: Path) -> dict:
    flat_p, flat_i = by_point(read(root / "flat_position")), by_point(read(root / "flat_impedance"))
    walk_p, walk_i = read(root / "walk_position"), read(root / "walk_impedance")
    points = sorted(flat_p)
    cut = _ratio(by_point(walk_i, 20.0), by_point(walk_p, 20.0), points)
    out: dict = {"points": [list(p) for p in points], "flat_cot_ratio": _ratio(flat_i, flat_p, points),
                 "cot_cut_20": {k: 1.0 - v for k, v in cut.items()},
                 "walk": {"position": _verdicts(walk_p, walk_ok), "impedance+inclination": _verdicts(walk_i, walk_ok)},
                 "stand": {"position": _verdicts(read(root / "stand_position"), stand_ok),
                           "impedance+inclination": _verdicts(read(root / "stand_impedance"), stand_ok)}}
    if (root / "thermal" / "sweep.csv").exists():
        keys = ("terrain.angle_deg", "sim.uncertainty.thermal_resistance_scale",
                "sim.uncertainty.thermal_capacity_scale", "status", "cot", "mean_velocity_mps", "mean_power_w")
        out["thermal"] = [{k: row[k] for k in keys} for row in read(root / "thermal")]
    return out


def _num(text: str) -> float | None:
    return None if text in ("", "None", "inf") else float(text)


def _grid(values: dict, points: list) -> np.ndarray:
    f = sorted({p[0] for p in points})
    g = sorted({p[1] for p in points})
    return np.array([[values[str((fi, gi))] for fi in f] for gi in g]), f, g


def plot(out: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    points = [tuple(p) for p in out["points"]]
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6))
    for ax, name, title, ref in ((axes[0], "flat_cot_ratio", "flat CoT impedance / position", "paper 1.19"),
                                 (axes[1], "cot_cut_20", "CoT cut at 20 deg (1 - imp/pos)", "paper 0.85")):
        m, f, g = _grid(out[name], points)
        im = ax.imshow(m, origin="lower", cmap="viridis")
        for (j, i), v in np.ndenumerate(m):
            ax.text(i, j, f"{v:.2f}", ha="center", va="center", color="w")
        ax.set_xticks(range(len(f)), [f"{x:g}" for x in f])
        ax.set_yticks(range(len(g)), [f"{x:g}" for x in g])
        ax.set_xlabel("foot friction scale (terrain.friction)")
        ax.set_ylabel("gear friction scale")
        ax.set_title(f"{title}\n({ref})")
        fig.colorbar(im, ax=ax)
    ax = axes[2]
    rows, labels = [], []
    for kind in ("walk", "stand"):
        for ctl, angles in out[kind].items():
            for a, pts in angles.items():
                rows.append([pts[str(p)]["ok"] for p in points])
                labels.append(f"{kind} {float(a):g} deg {'pos' if ctl == 'position' else 'imp+inc'}")
    ax.imshow(np.array(rows, dtype=float), cmap="RdYlGn", vmin=0, vmax=1, aspect="auto")
    ax.set_yticks(range(len(labels)), labels, fontsize=8)
    ax.set_xticks(range(len(points)), [f"{p[0]:g}/{p[1]:g}" for p in points], rotation=60, fontsize=8)
    ax.set_xlabel("foot friction / gear friction scale")
    ax.set_title("verdict (green = success)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv: list[str]) -> None:
    root = Path(argv[1])
    out = conclusions(root)
    here = Path(__file__).resolve().parent
    (here / "sensitivity.json").write_text(json.dumps(out, indent=1, sort_keys=True) + "\n")
    plot(out, here / "sensitivity.png")


if __name__ == "__main__":
    main(sys.argv)
