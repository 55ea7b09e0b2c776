"""Writing results so that an interrupted run never leaves a half-written file that looks complete.

Every file is written to a temporary sibling and moved into place with :func:`os.replace` (atomic on
POSIX). A run's folder is assembled under ``.<out>.partial-*`` (with an owner record) and renamed to
``<out>`` only when all of it is written, with a marker listing its files
(:mod:`weaver_sandbox.io.outdir`); an earlier folder at ``<out>`` is replaced only then, and only if
the sandbox wrote everything in it.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import shutil
import tempfile
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path

import numpy as np

from weaver_sandbox.io import outdir
from weaver_sandbox.io.series import csv_chunks


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temp file in the same folder, fsync, rename)."""
    return atomic_write_chunks(path, (data,))


def atomic_write_chunks(path: str | os.PathLike, chunks: Iterable[bytes]) -> Path:
    """Write the concatenation of ``chunks`` to ``path`` atomically, one chunk in memory at a time
    (temp file in the same folder, fsync, rename; an interrupted write leaves no ``path``)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, 0o666 & ~_umask())  # mkstemp's 0600 would hide results from other users
        with os.fdopen(fd, "wb") as f:
            for chunk in chunks:
                f.write(chunk)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    return path


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Text variant of :func:`atomic_write_bytes` (UTF-8)."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def json_safe(value):
    """Convert numpy scalars/arrays and non-finite floats into JSON-safe values (inf -> "inf")."""
    if isinstance(value, Mapping):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_safe(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
    return value


def atomic_write_json(path: str | os.PathLike, data) -> Path:
    """Write ``data`` as indented JSON, atomically."""
    return atomic_write_text(path, json.dumps(json_safe(data), indent=2, sort_keys=False) + "\n")


def flatten_series(series: Mapping[str, np.ndarray], joint_names: list[str]) -> dict[str, np.ndarray]:
    """Flatten (N, ...) arrays into named 1-D columns for a CSV.

    ``q_rad`` of shape (N, 6, 5) becomes ``q_rad_l1_coxa`` ... ``q_rad_l6_tarsus``; (N, 6, 3) becomes
    ``foot_world_m_l1_x`` ...; (N, 3) becomes ``body_pos_m_x`` ...; (N, 6) becomes ``contact_l1``.
    """
    axes_xyz = ["x", "y", "z"]
    columns: dict[str, np.ndarray] = {}
    for name, arr in series.items():
        arr = np.asarray(arr)
        if arr.ndim == 1:
            columns[name] = arr
        elif arr.ndim == 2:
            labels = axes_xyz if arr.shape[1] == 3 else [f"l{i + 1}" for i in range(arr.shape[1])]
            for i, lab in enumerate(labels):
                columns[f"{name}_{lab}"] = arr[:, i]
        elif arr.ndim == 3:
            inner = joint_names if arr.shape[2] == len(joint_names) else axes_xyz
            for i in range(arr.shape[1]):
                for j, lab in enumerate(inner):
                    columns[f"{name}_l{i + 1}_{lab}"] = arr[:, i, j]
        else:
            raise ValueError(f"series {name!r} has unsupported shape {arr.shape}")
    return columns


def series_to_csv(series: Mapping[str, np.ndarray], joint_names: list[str]) -> str:
    """CSV text of a flattened time series (one row per control tick), all in memory: short series only
    (a run's folder gets :func:`write_series_csv`)."""
    return b"".join(csv_chunks(flatten_series(series, joint_names))).decode("utf-8")


def write_series_csv(path: str | os.PathLike, series: Mapping[str, np.ndarray], joint_names: list[str]) -> Path:
    """Write the CSV of :func:`series_to_csv` to ``path`` atomically, a block of rows at a time (memory
    bounded however long the series; same bytes)."""
    return atomic_write_chunks(path, csv_chunks(flatten_series(series, joint_names)))


def read_json_record(path: str | os.PathLike, require: tuple[str, ...] = ()) -> dict | None:
    """The JSON object in ``path`` if it is complete and has every key in ``require``; None for a missing,
    truncated, corrupt or foreign file (a caller redoes that record instead of failing on it)."""
    data = outdir.read_json_object(path)
    if data is None or any(k not in data for k in require):
        return None
    return data


@contextlib.contextmanager
def staged_directory(out_dir: str | os.PathLike, *, kind: str = "result") -> Iterator[Path]:
    """Yield a staging folder; on success it gets a marker (:data:`outdir.MARKER`, ``kind``) and replaces
    ``out_dir`` in one rename.

    On an exception (or Ctrl-C) the staging folder is removed and ``out_dir`` is left as it was, so a
    folder at ``out_dir`` is always a complete result. If ``out_dir`` holds anything the sandbox did
    not write, :class:`outdir.OutDirError` is raised and the staging folder is kept (its path is in
    the message).
    """
    out = Path(out_dir)
    out.parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=out.parent))
    os.chmod(stage, 0o777 & ~_umask())  # mkdtemp's 0700 would hide results from other users
    try:
        atomic_write_json(stage / outdir.OWNER, outdir.owner_record())
        yield stage
        atomic_write_json(stage / outdir.MARKER, outdir.marker_record(stage, kind))
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    (stage / outdir.OWNER).unlink()  # from here on the folder is never removed automatically
    outdir.move_into_place(stage, out)  # an earlier result is set aside in an owned folder, removed after
