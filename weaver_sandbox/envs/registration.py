"""The environment ids and their registration with gymnasium (cheap: imports nothing but gymnasium, D-210)."""

from __future__ import annotations

#: Where gymnasium finds the environment class (imported by ``gym.make``, not here).
ENTRY_POINT = "weaver_sandbox.envs.hexapod:WeaverEnv"
#: Registered id -> its default keyword arguments.
ENV_IDS: dict[str, dict] = {
    "weaver/Hexapod-v0": {},
    "weaver/HexapodFlat-v0": {"scenario": "flat"},
    "weaver/HexapodSlope-v0": {"scenario": "slope_20"},
    "weaver/HexapodTestbed-v0": {"scenario": "testbed"},
}


def register_envs() -> None:
    """Register :data:`ENV_IDS` with gymnasium (idempotent)."""
    import gymnasium

    for env_id, kwargs in ENV_IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(env_id, entry_point=ENTRY_POINT, kwargs=dict(kwargs))
