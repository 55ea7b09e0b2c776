"""Lockstep bus vs direct session (issue 29, D-200): slope_20, impedance + inclination, 12 s, one seed.

Runs the direct session behind the protocol's rounding once and ``--runs`` lockstep bus runs, and prints
per run: whether its record is identical to the first bus run's, the largest difference per channel
against the direct run (encoder ticks, current units, s), the body path gap (m) and the wall time (s).
``python benchmarks/lockstep_equality.py [--runs 2] [--duration 12]``; start CPU burners beside it to
check that the host's load changes nothing.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from weaver_sandbox.config.hardware import load_hardware_config
from weaver_sandbox.config.scenario import load_scenario
from weaver_sandbox.studies.bus_comparison import run_through_bus
from weaver_sandbox.studies.lockstep import differences, run_direct_lockstep

OVERRIDES = ["terrain.run_up_m=0.2"]
KEYS = ("t_s", "q_rad", "q_goal_rad", "current_a")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=2)
    parser.add_argument("--duration", type=float, default=12.0)
    args = parser.parse_args()
    t0 = time.perf_counter()
    direct = run_direct_lockstep(load_scenario("slope_20", OVERRIDES), args.duration, 0.1, 1.0, load_hardware_config())
    print(f"direct: {len(direct.adapter['t_s'])} ticks in {time.perf_counter() - t0:.1f} s")
    first = None
    for k in range(args.runs):
        t0 = time.perf_counter()
        bus = run_through_bus("slope_20", OVERRIDES, args.duration, 0.1, 1.0, pacing="lockstep")
        wall = time.perf_counter() - t0
        first = first or bus
        same = all(np.array_equal(first.adapter[key], bus.adapter[key]) for key in KEYS) and np.array_equal(
            first.series["body_pos_m"], bus.series["body_pos_m"])
        n = min(len(direct.series["t_s"]), len(bus.series["t_s"]))
        gap = float(np.abs(direct.series["body_pos_m"][:n] - bus.series["body_pos_m"][:n]).max())
        print(f"bus run {k + 1}: identical to run 1: {same}; vs direct {differences(direct.adapter, bus.adapter)}; "
              f"body path gap {gap:.3g} m; {wall:.1f} s wall; {bus.bus_summary}")


if __name__ == "__main__":
    main()
