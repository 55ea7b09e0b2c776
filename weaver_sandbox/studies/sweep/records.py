"""The files of a sweep's folder: design.json, one JSON file per finished run (``runs/<run id>.json``)."""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

from weaver_sandbox.io.results import atomic_write_json, json_safe, read_json_record
from weaver_sandbox.studies.batch import RunRecord
from weaver_sandbox.studies.batch.run_folder import ordered_metrics
from weaver_sandbox.studies.sweep.design import Sweep, SweepRun

#: Keys of a run record that differ between two executions of the same run (timing, host).
VOLATILE_KEYS = ("wall_time_s", "host", "pid")
#: Keys without which a run file is not a finished run (a truncated or foreign file is run again).
RECORD_KEYS = ("run_id", "status", "metrics")
#: The sweep folder's record of the files its last aggregation wrote (name -> size in bytes), so a
#: rerun refuses to overwrite one the user changed since.
WRITTEN = ".weaver-sweep-written.json"
WRITTEN_FORMAT = "weaver-sweep-written"


def run_file(out_dir: Path, rid: str) -> Path:
    """The result file of run ``rid``: ``DIR/runs/<rid>.json``."""
    return Path(out_dir) / "runs" / f"{rid}.json"


def run_record(run: SweepRun, sweep: Sweep, record: RunRecord) -> dict:
    """The JSON-ready file content of a finished run: its place in the design, status, metrics, where it ran."""
    return {"run_id": run.run_id, "sweep": sweep.name, "index": run.index, "point": run.point,
            "replicate": run.replicate, "base": run.base, "scenario": run.scenario.name, "seed": run.seed,
            "params": run.params, "overrides": run.overrides, "status": record.status, "message": record.message,
            "metrics": json_safe(ordered_metrics(record.metrics)), "wall_time_s": record.wall_time_s,
            "host": record.host, "pid": record.pid}


def count_stale(sweep: Sweep, out: Path) -> int:
    """Run files in ``out/runs`` that belong to no run of the design (an earlier version of the file)."""
    ids = {r.run_id for r in sweep.runs}
    return sum(1 for p in (Path(out) / "runs").glob("*.json") if p.stem not in ids)


def write_design(sweep: Sweep, out: Path) -> Path:
    """``out/design.json``: the expanded design, one entry per run."""
    s = sweep.spec
    design = {"sweep": sweep.name, "file": str(sweep.path), "bases": s.bases, "swept_keys": s.swept_keys,
              "seeds": s.seeds, "common_seeds": s.common_seeds, "root_seed": s.root_seed, "metrics": s.metrics,
              "runs": [{"index": r.index, "run_id": r.run_id, "point": r.point, "replicate": r.replicate,
                        "base": r.base, "params": r.params, "seed": r.seed, "overrides": r.overrides}
                       for r in sweep.runs]}
    return atomic_write_json(Path(out) / "design.json", design)


def comparable(record: Mapping) -> dict:
    """A run record without the keys that legitimately differ between executions (timing, host)."""
    return {k: v for k, v in record.items() if k not in VOLATILE_KEYS}


def valid_record(record: Mapping | None, rid: str, numeric: tuple[str, ...] = ()) -> bool:
    """True if ``record`` (a parsed run file) is a finished run ``rid``: every :data:`RECORD_KEYS`, the
    right run id, a text status, a metrics mapping, and a number or null for each ``numeric`` metric
    present (the ones aggregated); anything else is run again, never aggregated."""
    if not (record is not None and record.get("run_id") == rid and isinstance(record.get("status"), str)
            and isinstance(record.get("metrics"), Mapping)):
        return False
    metrics = record["metrics"]
    return all(metrics.get(k) is None or (isinstance(metrics[k], (int, float)) and not isinstance(metrics[k], bool))
               for k in numeric)


def load_records(sweep: Sweep, out: str | os.PathLike) -> dict[str, dict]:
    """run_id -> record of every finished run of the design (files of other designs are ignored)."""
    records = {}
    for r in sweep.runs:
        record = read_json_record(run_file(Path(out), r.run_id), require=RECORD_KEYS)
        if record is not None and valid_record(record, r.run_id, tuple(sweep.spec.metrics)):
            records[r.run_id] = record
    return records


def broken_files(sweep: Sweep, out: str | os.PathLike, done: Mapping[str, dict]) -> list[Path]:
    """Run files of the design that exist but are not a finished run (truncated, corrupt, incomplete)."""
    ids = sorted({r.run_id for r in sweep.runs} - set(done))
    return [p for p in (run_file(Path(out), rid) for rid in ids) if os.path.lexists(p)]


def write_written(out: Path, names: list[str]) -> Path:
    """Record the size of each of ``names`` (files of ``out`` this sweep just wrote) in :data:`WRITTEN`."""
    sizes = {n: (Path(out) / n).stat().st_size for n in sorted(set(names)) if (Path(out) / n).is_file()}
    return atomic_write_json(Path(out) / WRITTEN, {"format": WRITTEN_FORMAT, "files": sizes})


def overwrite_problem(sweep: Sweep, out: str | os.PathLike) -> str | None:
    """Why running ``sweep`` into ``out`` would overwrite something the user has, or None: a run file's
    place taken by a folder (or anything but a file), or a file the last aggregation wrote (design.json,
    sweep.csv, summary.csv, plots) whose size changed since."""
    out = Path(out)
    for r in sweep.runs:
        f = run_file(out, r.run_id)
        if os.path.lexists(f) and (f.is_symlink() or not f.is_file()):
            return f"runs/{f.name} is not a file; weaver never deletes what it did not write: move it away"
    written = read_json_record(out / WRITTEN, require=("format", "files"))
    files = written.get("files") if written and written.get("format") == WRITTEN_FORMAT else None
    for name, size in (files.items() if isinstance(files, Mapping) else ()):
        path = out / str(name)
        if os.path.lexists(path) and (not path.is_file() or path.stat().st_size != size):
            return (f"{name} was changed after weaver wrote it; weaver never overwrites what it did not write: "
                    "move it away (the sweep writes it again)")
    return None
