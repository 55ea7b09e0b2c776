"""The lifetime of a local worker process: it starts deaf to Ctrl-C and dies with the process that made it.

* Ctrl-C in a terminal reaches the whole process group; only the parent acts on it (it stops the pool,
  then cleans up). A worker cannot be interrupted from its first instruction: it is spawned inside
  :meth:`WorkerPoolExecutor.submit`, which holds SIGINT back (:func:`sigint_deferred`: blocked in the
  spawning thread, and a blocked signal stays blocked across ``fork`` and ``exec``), and its
  initializer ignores SIGINT before it unblocks it, so a Ctrl-C during a worker's start prints no
  half-imported traceback. The parent does not lose that Ctrl-C: it raises it once ``submit`` has
  made the new worker one of the pool's (it used to ignore SIGINT for the spawn, and a Ctrl-C in
  those few milliseconds was dropped).
* A parent killed with SIGKILL cannot stop its workers. On Linux each worker asks the kernel for
  SIGKILL when its parent ends (``prctl(PR_SET_PDEATHSIG)``); everywhere a watchdog thread in the
  worker ends it within :data:`WATCHDOG_PERIOD_S` once its parent pid changes (it was re-parented).
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import ctypes
import ctypes.util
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
def sigint_deferred() -> Iterator[None]:
    """SIGINT held back for the block and acted on when it ends, never lost (main thread only;
    elsewhere a no-op).

    SIGINT is blocked in this thread, so a process started in the block inherits it blocked; a SIGINT
    the kernel hands to another thread of this process meanwhile is recorded instead of raised. At the
    end the mask and the handler are put back and a SIGINT that came is raised again, through the
    handler that was there before (a KeyboardInterrupt for Python's default). Nothing is held back
    without ``signal.pthread_sigmask`` (Windows) or under a handler installed outside Python
    (``getsignal`` None: it could not be put back).
    """
    if (threading.current_thread() is not threading.main_thread() or not hasattr(signal, "pthread_sigmask")
            or signal.getsignal(signal.SIGINT) is None):
        yield
        return
    came: list[int] = []
    old_handler = signal.signal(signal.SIGINT, lambda signum, _frame: came.append(signum))
    old_mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old_mask)  # a pending SIGINT is recorded here
        signal.signal(signal.SIGINT, old_handler)
    if came:
        signal.raise_signal(signal.SIGINT)


class WorkerPoolExecutor(cf.ProcessPoolExecutor):
    """A process pool whose ``submit`` holds a Ctrl-C back (:func:`sigint_deferred`) while it may start a
    worker: the worker inherits SIGINT blocked, and the parent raises the KeyboardInterrupt only once
    that worker is one of the pool's, so stopping the pool stops it too."""

    def submit(self, fn, /, *args, **kwargs):
        with sigint_deferred():
            return super().submit(fn, *args, **kwargs)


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

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # drops a SIGINT held since the spawn
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    die_with_parent(parent_pid)
    restore_registrations(snapshots)
