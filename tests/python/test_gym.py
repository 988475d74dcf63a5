"""The Gymnasium environment secure_caev.SecureCaevEnv over the packed FMU, registered as
"SecureCaev-v0".

The environment drives the FMU input `defender.u_rl` with `defender.mode = 4` (external agent).
An FMU without that input fails here with a clear message (it is not skipped).
"""

import numpy as np
import pytest

import gymnasium

import secure_caev
from secure_caev.gym_env import ACTION_INPUT, EXTERNAL_MODE, SecureCaevEnv, check_model_description


def require_external_input(fmu_path, model_description):
    try:
        check_model_description(model_description)
        return
    except RuntimeError as err:
        message = f"{fmu_path}: {err}"
    pytest.fail(message, pytrace=False)


@pytest.fixture
def env(fmu_path, model_description):
    require_external_input(fmu_path, model_description)
    e = SecureCaevEnv(fmu_path)
    yield e
    e.close()


def test_fmu_has_the_external_defender_input(fmu_path, model_description):
    by_name = {v.name: v for v in model_description.modelVariables}
    assert ACTION_INPUT in by_name, (
        f"{fmu_path}: modelDescription.xml has no variable {ACTION_INPUT!r}; the Gymnasium environment "
        f"needs it as a Real input read by the core when defender.mode = {EXTERNAL_MODE}")
    v = by_name[ACTION_INPUT]
    assert (v.causality, v.type) == ("input", "Real"), (v.causality, v.type)
    assert int(by_name["defender.mode"].max) >= EXTERNAL_MODE, "defender.mode does not allow 4 (external)"


def rollout(env, seed, n=50, action_seed=1):
    rng = np.random.default_rng(action_seed)
    obs0, info0 = env.reset(seed=seed)
    trace = [obs0.copy()]
    rewards = []
    for _ in range(n):
        obs, reward, terminated, truncated, info = env.step(rng.uniform(-10, 10, size=1).astype(np.float32))
        trace.append(obs.copy())
        rewards.append(reward)
        if terminated or truncated:
            break
    return np.array(trace), np.array(rewards), info0


def test_reset_random_steps_and_restore(env):
    obs0, info0 = env.reset(seed=123)
    assert obs0.shape == (2,) and np.all(np.isfinite(obs0)), obs0
    assert env.observation_space.contains(obs0)
    assert info0["time"] == 0.0
    component = env.fmu.component
    env.action_space.seed(0)
    for k in range(50):
        action = env.action_space.sample()
        obs, reward, terminated, truncated, info = env.step(action)
        assert obs.shape == (2,) and np.all(np.isfinite(obs)), (k, obs)
        assert reward in (10.0, -1000.0), reward
        assert info["paper_reward"] == reward
        assert reward == (10.0 if abs(obs[0]) <= 1.0 else -1000.0)
        assert info["time"] == pytest.approx(0.1 * (k + 1), abs=1e-9)
        # the action reaches the FMU: its output u_rl is the held action (within the bounds)
        assert info["u_rl"] == pytest.approx(float(np.clip(action[0], -10, 10)), abs=1e-12), (info["u_rl"], action)
        assert not terminated and not truncated, info
    again, info = env.reset()
    assert np.array_equal(again, obs0), (again, obs0)
    assert info["time"] == 0.0
    assert env.fmu.component == component, "reset must restore the FMU state, not re-instantiate"


def test_same_seed_same_episode(env):
    a_obs, a_rew, a_info = rollout(env, seed=7)
    env.reset(seed=99)
    env.step(np.array([3.0], dtype=np.float32))
    b_obs, b_rew, b_info = rollout(env, seed=7)
    assert a_info == b_info
    assert np.array_equal(a_obs, b_obs) and np.array_equal(a_rew, b_rew)
    c_obs, _, c_info = rollout(env, seed=8)
    assert (c_info["delta_a"], c_info["onset"]) != (a_info["delta_a"], a_info["onset"])


def test_attack_distribution_and_truncation(fmu_path, model_description):
    require_external_input(fmu_path, model_description)
    env = SecureCaevEnv(fmu_path, max_episode_steps=5)
    try:
        _, info = env.reset(seed=0)
        scenarios = [info] + [env.reset()[1] for _ in range(199)]
        nominal = [s for s in scenarios if s["delta_a"] == s["delta_i"] == 0.0]
        attacked = [s for s in scenarios if s not in nominal]
        assert 0 < len(nominal) < 60, len(nominal)
        assert all(-12 <= s["delta_a"] <= 12 and -30 <= s["delta_i"] <= 30 and 0 <= s["onset"] <= 30 for s in attacked)
        # a forced scenario, and truncation after max_episode_steps
        obs, info = env.reset(options={"delta_a": 10.0, "delta_i": -2.0, "onset": 0.0})
        assert (info["delta_a"], info["delta_i"], info["onset"]) == (10.0, -2.0, 0.0)
        flags = [env.step(np.array([0.0], dtype=np.float32))[2:4] for _ in range(5)]
        assert flags == [(False, False)] * 4 + [(False, True)]
    finally:
        env.close()


@pytest.mark.filterwarnings("ignore:.*WARN:")
def test_gymnasium_env_checker(env):
    from gymnasium.utils.env_checker import check_env

    check_env(env, skip_render_check=True)


@pytest.mark.filterwarnings("ignore:.*WARN:")
def test_registered_as_secure_caev_v0(fmu_path, model_description):
    """gymnasium.make("SecureCaev-v0", fmu=...) builds the package's environment, which passes
    Gymnasium's own checker and runs an episode step with the action reaching the FMU."""
    from gymnasium.utils.env_checker import check_env

    require_external_input(fmu_path, model_description)
    assert secure_caev.ENV_ID == "SecureCaev-v0" and "SecureCaev-v0" in gymnasium.registry
    env = gymnasium.make("SecureCaev-v0", fmu=fmu_path, max_episode_steps=10)
    try:
        assert isinstance(env.unwrapped, SecureCaevEnv)
        check_env(env.unwrapped, skip_render_check=True)
        obs, info = env.reset(seed=3, options={"delta_a": 0.0, "delta_i": 0.0, "onset": 0.0})
        obs, reward, terminated, truncated, info = env.step(np.array([2.5], dtype=np.float32))
        assert info["u_rl"] == 2.5 and info["time"] == pytest.approx(0.1)
        assert env.observation_space.contains(obs) and reward in (10.0, -1000.0)
    finally:
        env.close()
