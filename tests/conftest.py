"""Suite-wide: Ctrl-C tests see SIGINT as a user's terminal delivers it; real-time tests run alone.

* A suite started as a background job of a non-interactive shell (``(pytest &)``, some CI runners)
  inherits an ignored SIGINT, and so would every process a test starts: Python then installs no
  KeyboardInterrupt handler and a Ctrl-C test sees its command run to the end. The suite restores
  Python's default handler first.
* A test must leave the process's SIGINT disposition as it found it (a leak would make every later
  Ctrl-C test in this process fail for a reason far from the test that caused it).
* The suite runs in two processes (pytest-xdist, ``-n 2`` in pyproject.toml). A test marked
  ``realtime`` (a servo bus or emulator paced by the wall clock) runs with the other process
  paused: it holds a file lock exclusively that every other test holds shared, so its timing meets
  only the machine's own load, as in a one-process run. A turnstile lock keeps it from waiting
  behind an endless stream of short shared holders.
"""

import fcntl
import os
import signal

import pytest


def pytest_configure(config):
    if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)


@pytest.fixture(autouse=True)
def _sigint_disposition_is_kept(request):
    before = signal.getsignal(signal.SIGINT)
    yield
    after = signal.getsignal(signal.SIGINT)
    if after is not before:
        signal.signal(signal.SIGINT, before)
        pytest.fail(f"{request.node.nodeid} left SIGINT set to {after!r} (was {before!r})", pytrace=False)


@pytest.fixture(scope="session")
def _shared_locks(tmp_path_factory):
    """(turnstile, room) file descriptors in the folder every xdist worker shares; None when alone."""
    if not os.environ.get("PYTEST_XDIST_WORKER"):
        yield None
        return
    folder = tmp_path_factory.getbasetemp().parent  # pytest-N/, above each worker's popen-gwK/
    fds = tuple(os.open(folder / name, os.O_RDWR | os.O_CREAT, 0o600) for name in ("turnstile.lock", "room.lock"))
    yield fds
    for fd in fds:
        os.close(fd)


@pytest.fixture(autouse=True)
def _realtime_runs_alone(request, _shared_locks):
    """Hold the room shared for an ordinary test, exclusively for a ``realtime`` one."""
    if _shared_locks is None:
        yield
        return
    turnstile, room = _shared_locks
    fcntl.flock(turnstile, fcntl.LOCK_EX)
    if request.node.get_closest_marker("realtime"):
        fcntl.flock(room, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(room, fcntl.LOCK_UN)
            fcntl.flock(turnstile, fcntl.LOCK_UN)
        return
    fcntl.flock(room, fcntl.LOCK_SH)
    fcntl.flock(turnstile, fcntl.LOCK_UN)
    try:
        yield
    finally:
        fcntl.flock(room, fcntl.LOCK_UN)
