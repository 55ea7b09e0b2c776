"""Gymnasium environments of Weaver (orchestration layer; needs the ``gym`` extra: ``pip install -e .[gym]``).

``import gymnasium as gym; env = gym.make("weaver/Hexapod-v0")`` works once these ids are registered: by
gymnasium itself through the ``gymnasium.envs`` entry point of an installed weaver-sandbox, or by
importing this package. Ids (keyword arguments of :class:`WeaverEnv` can be passed to ``gym.make``):

* ``weaver/Hexapod-v0``: ``scenario=`` any scenario (default ``flat``);
* ``weaver/HexapodFlat-v0``, ``weaver/HexapodSlope-v0`` (``slope_20``), ``weaver/HexapodTestbed-v0``.

Spaces, reward and termination: :mod:`weaver_sandbox.envs.hexapod`; the controller the actions drive,
which also deploys a policy: :mod:`weaver_sandbox.core.controllers.policy`.
"""

from __future__ import annotations

from weaver_sandbox.envs.hexapod import DEFAULT_EPISODE_S, Reward, WeaverEnv

ENTRY_POINT = "weaver_sandbox.envs.hexapod:WeaverEnv"
#: Registered id -> its default keyword arguments.
ENV_IDS: dict[str, dict] = {
    "weaver/Hexapod-v0": {},
    "weaver/HexapodFlat-v0": {"scenario": "flat"},
    "weaver/HexapodSlope-v0": {"scenario": "slope_20"},
    "weaver/HexapodTestbed-v0": {"scenario": "testbed"},
}


def register_envs() -> None:
    """Register :data:`ENV_IDS` with gymnasium (idempotent; the ``gymnasium.envs`` entry point)."""
    import gymnasium

    for env_id, kwargs in ENV_IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(env_id, entry_point=ENTRY_POINT, kwargs=dict(kwargs))


register_envs()

__all__ = ["DEFAULT_EPISODE_S", "ENV_IDS", "Reward", "WeaverEnv", "register_envs"]
