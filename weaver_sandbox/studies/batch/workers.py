"""The lifetime of a local worker process: it starts deaf to Ctrl-C and dies with the process that made it.

* Ctrl-C in a terminal reaches the whole process group; only the parent acts on it (it stops the pool,
  then cleans up). A worker ignores SIGINT from its first instruction: it is spawned while the parent
  ignores SIGINT for the few milliseconds of the spawn (an ignored signal stays ignored across
  ``exec``, and Python then installs no KeyboardInterrupt handler), so a Ctrl-C during a worker's
  start no longer prints its half-imported traceback.
* A parent killed with SIGKILL cannot stop its workers. On Linux each worker asks the kernel for
  SIGKILL when its parent ends (``prctl(PR_SET_PDEATHSIG)``); everywhere a watchdog thread in the
  worker ends it within :data:`WATCHDOG_PERIOD_S` once its parent pid changes (it was re-parented).
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import multiprocessing.context
import os
import signal
import sys
import threading
from collections.abc import Iterator, Mapping

#: How often the watchdog of a worker checks that its parent still lives, in s.
WATCHDOG_PERIOD_S = 1.0
#: Exit status of a worker whose parent ended (the parent is not there to read it).
ORPHAN_EXIT = 70
_PR_SET_PDEATHSIG = 1  # linux/prctl.h


@contextlib.contextmanager
def sigint_ignored() -> Iterator[None]:
    """SIGINT ignored in this process for the block (only from the main thread; elsewhere a no-op)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


class WorkerProcess(multiprocessing.context.SpawnProcess):
    """A spawned process that starts with SIGINT ignored (see the module docstring)."""

    def start(self) -> None:
        with sigint_ignored():
            super().start()


class WorkerContext(multiprocessing.context.SpawnContext):
    """The ``spawn`` start method with :class:`WorkerProcess`: for ``ProcessPoolExecutor(mp_context=...)``."""

    Process = WorkerProcess


def die_with_parent(parent_pid: int) -> None:
    """End this process when ``parent_pid`` (its parent) ends: kernel death signal on Linux, plus a
    watchdog thread polling the parent pid every :data:`WATCHDOG_PERIOD_S`."""
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    if os.getppid() != parent_pid:  # the parent ended before the death signal was armed
        os._exit(ORPHAN_EXIT)
    threading.Thread(target=_watch_parent, args=(parent_pid,), name="weaver-parent-watchdog", daemon=True).start()


def _watch_parent(parent_pid: int) -> None:
    stop = threading.Event()
    while not stop.wait(WATCHDOG_PERIOD_S):
        if os.getppid() != parent_pid:
            os._exit(ORPHAN_EXIT)


def init_worker(parent_pid: int, snapshots: Mapping[str, Mapping[str, str]]) -> None:
    """A local worker's start: SIGINT ignored (Ctrl-C is the parent's), tied to the life of
    ``parent_pid``, run-time plug-in registrations restored."""
    from weaver_sandbox.studies.batch.pool import restore_registrations

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    die_with_parent(parent_pid)
    restore_registrations(snapshots)
