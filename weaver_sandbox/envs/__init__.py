"""Gymnasium environments of Weaver (orchestration layer; needs the ``gym`` extra: ``pip install -e .[gym]``).

Ids (keyword arguments of :class:`~weaver_sandbox.envs.hexapod.WeaverEnv` pass through ``gym.make``):

* ``weaver/Hexapod-v0``: ``scenario=`` any scenario (default ``flat``);
* ``weaver/HexapodFlat-v0``, ``weaver/HexapodSlope-v0`` (``slope_20``), ``weaver/HexapodTestbed-v0``.

They are registered by importing this package, by ``import weaver_sandbox`` when gymnasium is already
imported, or by gymnasium itself when the id names this module: ``gym.make("weaver_sandbox.envs:weaver/
Hexapod-v0")`` works in a fresh interpreter. (Gymnasium 1.x no longer loads ``gymnasium.envs`` entry
points, D-210.) Spaces, reward and termination: :mod:`weaver_sandbox.envs.hexapod`; the controller the
actions drive, which also deploys a policy: :mod:`weaver_sandbox.core.controllers.policy`.
"""

from __future__ import annotations

import importlib

from weaver_sandbox.envs.registration import ENTRY_POINT, ENV_IDS, register_envs

register_envs()

#: The environment's names, imported from :mod:`.hexapod` on first use (the simulator is not imported when
#: ``import weaver_sandbox`` only registers the ids).
_LAZY = ("DEFAULT_EPISODE_S", "Reward", "WeaverEnv")

__all__ = ["ENTRY_POINT", "ENV_IDS", "register_envs", *_LAZY]


def __getattr__(name: str):
    if name not in _LAZY:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module("weaver_sandbox.envs.hexapod"), name)
    globals()[name] = value
    return value
