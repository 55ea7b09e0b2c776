"""Suite-wide: Ctrl-C tests see SIGINT as a user's terminal delivers it; the slow tests start first.

* A suite started as a background job of a non-interactive shell (``(pytest &)``, some CI runners)
  inherits an ignored SIGINT, and so would every process a test starts: Python then installs no
  KeyboardInterrupt handler and a Ctrl-C test sees its command run to the end. The suite restores
  Python's default handler first.
* A test must leave the process's SIGINT disposition as it found it (a leak would make every later
  Ctrl-C test in this process fail for a reason far from the test that caused it).
* The suite runs in two processes (pytest-xdist, ``-n 2`` in pyproject.toml). The tests marked
  ``slow`` are collected first (each group in file order), so the two processes take the long
  simulations in turn at the start and the many short tests at the end even out their finishing
  times (longest first, as in list scheduling).

The suite's shared fixtures live here, its shared plain helpers in tests/support/ (tests/README.md).
"""

import signal

import pytest


def pytest_configure(config):
    if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)


def pytest_collection_modifyitems(items):
    items.sort(key=lambda item: 0 if item.get_closest_marker("slow") else 1)  # stable: file order in each group


@pytest.fixture(autouse=True)
def _sigint_disposition_is_kept(request):
    before = signal.getsignal(signal.SIGINT)
    yield
    after = signal.getsignal(signal.SIGINT)
    if after is not before:
        signal.signal(signal.SIGINT, before)
        pytest.fail(f"{request.node.nodeid} left SIGINT set to {after!r} (was {before!r})", pytrace=False)


@pytest.fixture
def client():
    """A PyBullet physics server of its own (DIRECT: headless, in this process), disconnected after the test."""
    import pybullet  # imported here: most tests never touch PyBullet
    from pybullet_utils.bullet_client import BulletClient

    c = BulletClient(connection_mode=pybullet.DIRECT)
    yield c
    c.disconnect()
