"""The Gymnasium environment: registry, env_checker, seeding, vector envs, the three action modes."""

import time

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

import weaver_sandbox  # noqa: E402, F401
from weaver_sandbox.core.controllers.policy import ACTION_MODES, OBS_SIZE, impedance_action  # noqa: E402
from weaver_sandbox.core.termination import COMPLETED  # noqa: E402
from weaver_sandbox.envs import ENV_IDS, WeaverEnv, register_envs  # noqa: E402

pytestmark = pytest.mark.sim


@pytest.mark.filterwarnings("ignore:.*infinity:UserWarning")  # velocities and currents are unbounded
@pytest.mark.parametrize("mode", ACTION_MODES)
def test_check_env_passes_in_every_action_mode(mode):
    env = WeaverEnv("flat", action=mode, max_episode_s=1.0)
    try:
        check_env(env, skip_render_check=True)
    finally:
        env.close()


def test_gym_make_through_the_registry():
    register_envs()  # idempotent
    assert set(ENV_IDS) <= set(gym.registry)
    env = gym.make("weaver/Hexapod-v0", max_episode_s=0.5)
    obs, info = env.reset(seed=0)
    assert obs.shape == (OBS_SIZE,) and env.observation_space.contains(obs)
    assert info["status"] == "" and set(info["impedance"]) == {"omega0_rad_s", "damping_ratio"}
    env.close()
    assert gym.make("weaver/HexapodSlope-v0", max_episode_s=0.5).unwrapped.scenario.name == "slope_20"


@pytest.mark.parametrize("code", [
    "import gymnasium as gym; import weaver_sandbox; e = gym.make('weaver/HexapodFlat-v0', max_episode_s=0.2)",
    "import gymnasium as gym; e = gym.make('weaver_sandbox.envs:weaver/Hexapod-v0', max_episode_s=0.2)",
])
def test_gym_make_in_a_fresh_interpreter(code):
    """After `import weaver_sandbox` (gymnasium imported first), or by the module-qualified id alone."""
    import subprocess
    import sys

    from support.paths import REPO_ROOT

    run = subprocess.run([sys.executable, "-c", code + "; print(e.reset(seed=0)[0].shape)"], cwd=REPO_ROOT,
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0 and run.stdout.strip() == f"({OBS_SIZE},)", run.stderr[-2000:]


def test_import_weaver_sandbox_stays_cheap_with_gymnasium_loaded():
    import subprocess
    import sys

    code = ("import sys, gymnasium, weaver_sandbox; "
            "print('weaver_sandbox.envs.hexapod' in sys.modules, 'pybullet' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120).stdout
    assert out.strip() == "False False"


def _rollout(env, seed, actions):
    obs0, _ = env.reset(seed=seed)
    out = [obs0]
    rewards = []
    for a in actions:
        obs, r, term, trunc, _ = env.step(a)
        out.append(obs)
        rewards.append(r)
        if term or trunc:
            break
    return np.array(out), np.array(rewards)


def test_seeded_runs_are_reproducible():
    env = WeaverEnv("flat", action="gait_residual", max_episode_s=1.0)
    actions = np.random.default_rng(1).uniform(-1, 1, (20, 30))
    obs_a, rew_a = _rollout(env, 0, actions)
    obs_b, rew_b = _rollout(env, 0, actions)
    env.close()
    np.testing.assert_array_equal(obs_a, obs_b)
    np.testing.assert_array_equal(rew_a, rew_b)


def test_episode_truncates_at_max_episode_s_and_matches_the_scenario_run():
    """The paper's impedance held as the action is the scenario's own impedance run: its CoT."""
    env = WeaverEnv("flat", action="impedance", max_episode_s=1.0)
    env.reset(seed=0)
    a = impedance_action()
    n, trunc, term = 0, False, False
    while not (trunc or term):
        _, _, term, trunc, info = env.step(a)
        n += 1
    assert trunc and not term and info["status"] == str(COMPLETED)
    assert n == env.sim.n_ticks
    got = env.sim.result().metrics
    want = weaver_sandbox.run_scenario(env.scenario).metrics
    assert got["distance_m"] == pytest.approx(want["distance_m"], rel=1e-9)
    env.close()


def test_observation_is_a_copy_not_the_sessions_arrays():
    env = WeaverEnv("flat", action="joint_targets", max_episode_s=0.5)
    obs, _ = env.reset(seed=0)
    obs[:] = 0.0
    assert np.any(env.sim.observation.q_rad != 0.0)
    env.close()


def test_reward_weights_are_configurable():
    with pytest.raises(weaver_sandbox.core.errors.InputError, match="unknown reward"):
        WeaverEnv(reward={"speed": 1.0})
    env = WeaverEnv(reward={"progress": 0.0, "energy": 1.0}, max_episode_s=0.5)
    env.reset(seed=0)
    _, r, *_ = env.step(env.action_space.sample())
    assert r < 0.0  # energy only: always a cost
    env.close()


@pytest.mark.parametrize("vector", ["sync", "async"])
def test_vector_envs(vector):
    register_envs()
    envs = gym.make_vec("weaver/HexapodFlat-v0", num_envs=2, vectorization_mode=vector,
                        vector_kwargs={"context": "spawn"} if vector == "async" else None,
                        max_episode_s=0.5)
    try:
        obs, _ = envs.reset(seed=[0, 1])
        assert obs.shape == (2, OBS_SIZE)
        for _ in range(3):
            obs, rew, term, trunc, _ = envs.step(envs.action_space.sample())
        assert rew.shape == (2,) and np.all(np.isfinite(obs))
    finally:
        envs.close()


def test_1000_random_action_steps_on_flat():
    env = gym.make("weaver/HexapodFlat-v0", max_episode_s=10.0)
    env.action_space.seed(0)
    env.reset(seed=0)
    t0 = time.perf_counter()
    for _ in range(1000):
        obs, r, term, trunc, _ = env.step(env.action_space.sample())
        assert np.isfinite(r)
        if term or trunc:
            env.reset()
    print(f"1000 steps: {time.perf_counter() - t0:.1f} s")
    env.close()
