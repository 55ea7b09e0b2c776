"""Memory of one run as ``weaver run`` makes it (simulate, metrics, series.csv; no plots), by duration.

Each duration runs in a fresh process. The peak-RSS counter (Linux VmHWM) is reset after the first
control tick, so start-up (imports, URDF, PyBullet) does not mask what the run itself adds; the
figure is (peak RSS after the first tick, to the end of writing the folder) - (RSS at the first
tick). Memory per simulated minute is the slope between the shortest and the longest duration.

Run:  python benchmarks/series_memory.py [--durations 30 120] [--scenario flat]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path


def _status_kib(field: str) -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1])
    raise RuntimeError(f"{field} not in /proc/self/status")


def measure(scenario: str, duration_s: float) -> dict:
    """One run in this process: RSS at the first tick and peak growth after it (MiB)."""
    from weaver_sandbox.config.scenario import load_scenario
    from weaver_sandbox.studies.batch import save_run
    from weaver_sandbox.studies.runner import run_scenario

    first = {}

    def on_tick(i: int, n: int) -> None:
        if i == 1:
            first["rss_kib"] = _status_kib("VmRSS")
            Path("/proc/self/clear_refs").write_text("5")  # reset VmHWM to the present RSS
        if i == n:
            first["loop_peak_kib"] = _status_kib("VmHWM")

    sc = load_scenario(scenario, [f"duration_s={duration_s}"])
    result = run_scenario(sc, on_tick=on_tick)
    with tempfile.TemporaryDirectory() as tmp:
        save_run(result, Path(tmp) / "run", plots=False)
        size = (Path(tmp) / "run" / "series.csv").stat().st_size
    peak, rss0 = _status_kib("VmHWM"), first["rss_kib"]
    return {"duration_s": duration_s, "ticks": len(result.series["t_s"]), "rss_first_tick_mib": rss0 / 1024,
            "loop_growth_mib": (first.get("loop_peak_kib", peak) - rss0) / 1024, "growth_mib": (peak - rss0) / 1024,
            "file_backed_mib_at_end": _status_kib("RssFile") / 1024, "series_csv_mib": size / 2**20}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--durations", type=float, nargs="+", default=[30.0, 120.0])
    ap.add_argument("--scenario", default="flat")
    ap.add_argument("--one", action="store_true", help=argparse.SUPPRESS)  # child process
    args = ap.parse_args()
    if args.one:
        print(json.dumps(measure(args.scenario, args.durations[0])))
        return
    rows = []
    for d in args.durations:
        out = subprocess.run([sys.executable, __file__, "--one", "--scenario", args.scenario, "--durations", str(d)],
                             capture_output=True, text=True, check=True).stdout
        rows.append(json.loads(out.strip().splitlines()[-1]))
        print(json.dumps(rows[-1]))
    a, b = rows[0], rows[-1]
    minutes = (b["duration_s"] - a["duration_s"]) / 60.0
    for key, what in (("loop_growth_mib", "while simulating"), ("growth_mib", "including metrics and series.csv")):
        if minutes > 0 and key in a:
            print(f"{args.scenario}: {(b[key] - a[key]) / minutes:.2f} MiB per simulated minute {what} "
                  f"({a[key]:.1f} MiB at {a['duration_s']:g} s, {b[key]:.1f} MiB at {b['duration_s']:g} s)")

if __name__ == "__main__":
    main()
