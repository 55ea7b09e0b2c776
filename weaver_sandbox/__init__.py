"""weaver-sandbox: reproduce the 30-DoF hexapod Weaver (Bjelonic, Kottege, Beckerle, IROS 2016).

Quick start (headless PyBullet; ``result.series`` is a dict of numpy arrays, one row per control tick)::

    import weaver_sandbox as ws
    scenario = ws.load_scenario("flat", ["duration_s=2", "controller.leg=impedance"])
    with ws.Simulation(scenario) as sim:        # one run, stepped a control tick at a time
        obs = sim.reset(seed=0)                 # what the robot senses: joints, currents, IMU
        while not sim.done:
            step = sim.step()                   # or sim.step(q_goal_rad): your own (6, 5) joint goals
    result = sim.result()                       # what ws.run_scenario(scenario) returns in one call
    print(result.status, result.metrics["distance_m"], result.series["body_pos_m"][-1])
    columns = result.columns()                  # 1-D columns as in series.csv (pandas.DataFrame(columns))

A Gymnasium environment (the ``gym`` extra): ``import gymnasium as gym; import weaver_sandbox;
env = gym.make("weaver/HexapodFlat-v0")`` (or ``gym.make("weaver_sandbox.envs:weaver/Hexapod-v0",
scenario="rubble")`` in any order), see :mod:`weaver_sandbox.envs`.

The public names (imported on first use, so ``import weaver_sandbox`` stays cheap): ``Simulation``,
``Step``, ``load_scenario``, ``run_scenario``, ``RunResult``. The tree is the three layers:

* ``core/`` -- the numpy core (robot, kinematics, gait, controllers, estimation, metrics, analysis);
  imports neither PyBullet nor dynamixel-sdk.
* ``sim/`` and ``hardware/`` -- the backends behind :class:`weaver_sandbox.core.interface.RobotInterface`
  (PyBullet; Dynamixel servos through dynamixel-sdk).
* ``config/``, ``studies/``, ``io/``, ``cli/`` -- orchestration: scenario files, runs and batches of
  runs, result folders and plots, the ``weaver`` command.
"""

from __future__ import annotations

import importlib
import sys

__version__ = "0.1.0"

#: Public name -> the module that defines it (imported by :func:`__getattr__` on first use).
_EXPORTS = {
    "Simulation": "weaver_sandbox.studies.session",
    "Step": "weaver_sandbox.studies.session",
    "load_scenario": "weaver_sandbox.config.scenario",
    "run_scenario": "weaver_sandbox.studies.runner",
    "RunResult": "weaver_sandbox.studies.runner",
}

__all__ = ["__version__", *_EXPORTS]

if "gymnasium" in sys.modules:  # gym.make("weaver/Hexapod-v0") after `import weaver_sandbox` (D-210)
    from weaver_sandbox.envs.registration import register_envs

    register_envs()


def __getattr__(name: str):
    """A public name, imported from its module the first time it is asked for (PEP 562)."""
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS})
