"""What C code prints: PyBullet writes to the process's file descriptors 1 and 2, bypassing sys.stdout."""

from __future__ import annotations

import contextlib
import ctypes
import os
import tempfile
from collections.abc import Callable, Iterator
from typing import IO

#: PyBullet's DIRECT connection prints this banner from C; anything else on stdout/stderr is a warning.
BANNER = "argv[0]="


@contextlib.contextmanager
def _fds_into(sink: IO[bytes]) -> Iterator[None]:
    """Point file descriptors 1 and 2 at ``sink`` for the block (C buffers flushed on both sides)."""
    libc = ctypes.CDLL(None)
    saved = [os.dup(1), os.dup(2)]
    libc.fflush(None)
    os.dup2(sink.fileno(), 1)
    os.dup2(sink.fileno(), 2)
    try:
        yield
    finally:
        libc.fflush(None)
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in saved:
            os.close(fd)


@contextlib.contextmanager
def captured_fds() -> Iterator[list[str]]:
    """Capture what C and Python write to file descriptors 1 and 2; yields a list filled with the lines on exit."""
    out: list[str] = []
    with tempfile.TemporaryFile(mode="w+b") as sink:
        try:
            with _fds_into(sink):
                yield out
        finally:
            sink.seek(0)
            out.extend(sink.read().decode(errors="replace").splitlines())


def captured_fd_output(fn: Callable[[], object]) -> str:
    """Run ``fn`` with file descriptors 1 and 2 redirected; return the text written there, unchanged."""
    with tempfile.TemporaryFile() as sink:
        with _fds_into(sink):
            fn()
        sink.seek(0)
        return sink.read().decode(errors="replace")
