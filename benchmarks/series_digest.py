"""The behaviour digest: sha256 of every recorded series of a fixed set of short runs.

Refactoring must leave it identical; a commit that corrects a physical fact records the new digest and
says why it changed. Runs: flat, rubble, slope_20 and testbed, ``--seconds`` (4) simulated seconds,
seed 0, both controller sets of the paper (position; impedance + inclination). One line per series,
``scenario set series sha256``, sorted; the status of each run and a sha256 of the whole listing last.

    python benchmarks/series_digest.py > benchmarks/series_digest.txt
    python benchmarks/series_digest.py | diff benchmarks/series_digest.txt -
"""

from __future__ import annotations

import argparse
import hashlib

import numpy as np

from weaver_sandbox.config.scenario import load_scenario
from weaver_sandbox.studies.experiments.sets import DEFAULT_SETS, parse_controller_set
from weaver_sandbox.studies.runner import run_scenario

SCENARIOS = ("flat", "rubble", "slope_20", "testbed")


def series_digests(name: str, set_key: str, seconds: float) -> tuple[str, dict[str, str]]:
    """(status, {series name: sha256 of its little-endian float64 / bool bytes}) of one run."""
    overrides = [*parse_controller_set(set_key).overrides(), f"duration_s={seconds}", "seed=0"]
    result = run_scenario(load_scenario(name, overrides))
    out = {}
    for key, arr in sorted(result.series.items()):
        a = np.ascontiguousarray(arr)
        a = a.astype("<f8") if a.dtype.kind == "f" else a
        out[key] = hashlib.sha256(a.tobytes()).hexdigest()
    return result.status, out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=4.0)
    args = parser.parse_args()
    lines = []
    for name in SCENARIOS:
        for set_key in DEFAULT_SETS:
            status, digests = series_digests(name, set_key, args.seconds)
            lines += [f"{name} {set_key} {k} {v}" for k, v in digests.items()]
            lines.append(f"{name} {set_key} status {status}")
    total = hashlib.sha256("\n".join(lines).encode()).hexdigest()
    print("\n".join(lines))
    print(f"all {total}")


if __name__ == "__main__":
    main()
