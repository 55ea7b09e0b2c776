"""One PyBullet physics client per simulated world, connected without Bullet's start-up banner
(:func:`connect`); DIRECT (headless) unless a window is asked for. No global state: the client is the
caller's and disconnects with it."""

from __future__ import annotations

from weaver_sandbox.sim.quiet import quiet_stdout_fd

with quiet_stdout_fd((1, 2)):
    import pybullet
from pybullet_utils.bullet_client import BulletClient


class _Client(BulletClient):
    """BulletClient whose ``__del__`` is a no-op when Ctrl-C interrupted its constructor.

    ``BulletClient.__del__`` reads ``self._client``; if the connection never finished, the lookup
    falls through to the pybullet module and prints a traceback at exit. Class-level defaults make
    the half-built object look disconnected instead.
    """

    _client = -1
    _pid = -1


def connect(gui: bool = False) -> BulletClient:
    """A new physics client: a PyBullet window with ``gui``, else DIRECT; Bullet's banner is kept off stdout."""
    with quiet_stdout_fd():
        return _Client(connection_mode=pybullet.GUI if gui else pybullet.DIRECT)
