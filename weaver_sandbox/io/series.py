"""A run's time series streamed to disk through a fixed-size buffer, read back (memory-mapped if long).

:class:`SeriesStream` holds ``chunk_ticks`` rows per key in memory; a full buffer is appended to one
spool file per key (anonymous temporary files: unlinked at creation, so nothing is left behind
even after a SIGKILL). :meth:`SeriesStream.arrays` reads a small spool back into memory and maps a large one
(above :data:`MAP_ABOVE_BYTES`) as copy-on-write ``np.memmap`` arrays of shape (n, ...) that the
operating system pages in and out: consumers index, slice and reduce either like ordinary arrays, and
a run's memory no longer grows with its length beyond that size.
:func:`csv_chunks` renders a series as CSV text a block of rows at a time, byte-identical to
formatting all rows at once.
"""

from __future__ import annotations

import csv
import io
import os
import tempfile
from collections.abc import Iterator, Mapping

import numpy as np
import numpy.typing as npt

#: Rows kept in memory per key before they are appended to the spool (256 ticks: ~0.45 MB for the
#: runner's 21 keys, 6.7 s of simulated time at the default 38 Hz control rate).
CHUNK_TICKS = 256
#: Rows per block of CSV text (~1 MB of text for the runner's 437 columns).
CSV_CHUNK_ROWS = 256
#: Spools up to this size (bytes, all keys) are read back into memory; larger ones are memory-mapped.
#: A map holds one file descriptor per key while its arrays live (CPython's mmap keeps a duplicate),
#: so a process that keeps many ordinary runs' series (batches in one process) must not map them.
#: 16 MiB: ~9600 ticks, 4.2 min of simulated time at 38 Hz.
MAP_ABOVE_BYTES = 16 * 2**20


class SeriesStream:
    """Per-tick rows of fixed shapes (``shapes[key]``, dtype ``dtypes[key]``) for up to ``capacity``
    ticks, buffered ``chunk_ticks`` at a time and appended to spool files in ``spool_dir`` (default:
    the temporary folder, ``TMPDIR``).

    Write a tick into ``row()[key]`` (views of the buffer's current row), then :meth:`commit`.
    """

    def __init__(self, shapes: Mapping[str, tuple[int, ...]], dtypes: Mapping[str, type], capacity: int, *,
                 chunk_ticks: int = CHUNK_TICKS, spool_dir: str | os.PathLike[str] | None = None) -> None:
        if chunk_ticks < 1 or capacity < 0:
            raise ValueError(f"chunk_ticks must be >= 1 and capacity >= 0 (got {chunk_ticks}, {capacity})")
        self.shapes = {k: tuple(s) for k, s in shapes.items()}
        self.dtypes = {k: np.dtype(dtypes[k]) for k in shapes}
        self.capacity = capacity
        self._rows = max(1, min(chunk_ticks, capacity))
        self._buf = {k: np.zeros((self._rows, *s), dtype=self.dtypes[k]) for k, s in self.shapes.items()}
        self._spool = {k: tempfile.TemporaryFile(dir=spool_dir) for k in self.shapes}
        self._fill = 0
        self.n = 0
        self._arrays: dict[str, np.ndarray] | None = None

    @property
    def buffers(self) -> dict[str, np.ndarray]:
        """The in-memory buffers, (chunk_ticks, ...) per key; row :attr:`slot` is the one being written."""
        return self._buf

    @property
    def slot(self) -> int:
        """Index of the buffer row the next tick goes to."""
        return self._fill

    def commit(self) -> None:
        """Close the current row (ticks beyond ``capacity`` raise IndexError, as an array would)."""
        if self._arrays is not None:
            raise RuntimeError("series already read back; no more ticks can be recorded")
        if self.n >= self.capacity:
            raise IndexError(f"series full ({self.capacity} ticks)")
        self._fill += 1
        self.n += 1
        if self._fill == self._rows:
            self._flush()

    def _flush(self) -> None:
        for k, buf in self._buf.items():
            self._spool[k].write(buf[: self._fill].tobytes())
        self._fill = 0

    def arrays(self) -> dict[str, np.ndarray]:
        """Every key as an (n, ...) ndarray: read into memory up to :data:`MAP_ABOVE_BYTES`, else a view
        of a copy-on-write memory map of its spool (writes stay private).
        The first call ends recording; later calls return the same arrays."""
        if self._arrays is None:
            self._flush()
            mapped = self.n * spool_bytes_per_tick(self.shapes, self.dtypes) > MAP_ABOVE_BYTES
            self._arrays = {k: self._map(k) if mapped else self._load(k) for k in self.shapes}
            for f in self._spool.values():
                f.close()  # the maps keep the (unlinked) files alive
            self._buf = {}
        return dict(self._arrays)

    def _load(self, key: str) -> np.ndarray:
        f = self._spool[key]
        f.flush()
        f.seek(0)
        data = np.fromfile(f, dtype=self.dtypes[key], count=self.n * int(np.prod(self.shapes[key])))
        return data.reshape((self.n, *self.shapes[key]))

    def _map(self, key: str) -> np.ndarray:
        shape = (self.n, *self.shapes[key])
        f = self._spool[key]
        f.flush()
        if self.n == 0 or self.dtypes[key].itemsize * int(np.prod(shape)) == 0:
            return np.zeros(shape, dtype=self.dtypes[key])
        return np.memmap(f, dtype=self.dtypes[key], mode="c", shape=shape).view(np.ndarray)  # plain arrays


def csv_chunks(columns: Mapping[str, np.ndarray], rows_per_chunk: int = CSV_CHUNK_ROWS) -> Iterator[bytes]:
    """UTF-8 CSV text of named 1-D columns (equal lengths): the header, then blocks of
    ``rows_per_chunk`` rows; every value as ``repr(float(v))``, lines ending in ``\\n``."""
    names = list(columns)
    n = len(next(iter(columns.values()))) if names else 0
    yield _csv_text([names])
    for start in range(0, n, rows_per_chunk):
        block = np.column_stack([np.asarray(columns[c][start:start + rows_per_chunk], dtype=float) for c in names])
        yield _csv_text([repr(float(v)) for v in row] for row in block)


def _csv_text(rows) -> bytes:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows(rows)
    return buf.getvalue().encode("utf-8")


def spool_bytes_per_tick(shapes: Mapping[str, tuple[int, ...]], dtypes: Mapping[str, npt.DTypeLike]) -> int:
    """Bytes one tick adds to the spool (disk, not memory)."""
    return sum(np.dtype(dtypes[k]).itemsize * int(np.prod(s)) for k, s in shapes.items())
