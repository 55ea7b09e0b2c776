"""The run-time profile of a finished batch: each run's simulated seconds and the wall seconds it took in
its worker, read from a results folder (``weaver reproduce --out FOLDER``: ``runs/**/run.json`` beside
``scenario.yaml``). The ETA test (tests/studies/batch/test_eta.py) replays the committed profile
``docs/performance/reproduce_quick_runs.json`` on a fake clock.

Run:  python benchmarks/run_time_profile.py results/reproduce > docs/performance/reproduce_quick_runs.json
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import yaml


def profile(folder: Path) -> dict:
    """{"runs": [{"run", "scenario", "sim_s", "wall_s"}, ...]} sorted by run folder, plus the batch's wall time."""
    runs = []
    for run_json in sorted(folder.glob("runs/**/run.json")):
        scenario = yaml.safe_load((run_json.parent / "scenario.yaml").read_text())
        runs.append({"run": run_json.parent.relative_to(folder).as_posix(), "scenario": scenario["name"],
                     "sim_s": float(scenario["duration_s"]),
                     "wall_s": round(float(json.loads(run_json.read_text())["wall_time_s"]), 3)})
    out: dict = {"source": f"weaver reproduce results folder {folder.name}", "runs": runs}
    report = folder / "reproduce.json"
    if report.is_file():
        record = json.loads(report.read_text())
        out.update(batch_wall_time_s=record.get("wall_time_s"), commit=record.get("commit"))
    return out


if __name__ == "__main__":
    print(json.dumps(profile(Path(sys.argv[1])), indent=1))
