"""The Gymnasium environment secure_caev.SecureCaevEnv over the packed FMU, registered as
"SecureCaev-v0": spaces an RL library takes as they are (normalised action scaled to the FMU's
bounds, finite observation box), the reward scale, episodes, the FMU's log categories, and the
errors for what it refuses.

The environment drives the FMU input `defender.u_rl` with the FMU's external `defender.mode`.
An FMU without that input fails here with a clear message (it is not skipped).
"""

import json
import logging
import warnings

import numpy as np
import pytest

import gymnasium

import secure_caev
from secure_caev.gym_env import (ACTION_INPUT, EXTERNAL, OBS_HIGH, REWARD_SCALE, SecureCaevEnv,
                                 check_model_description, external_mode)
from secure_caev.runs import ScenarioError, integer_codes

# An attack that drives the BMS current window to its discharge edge in the first FMU step and
# ends in a collision after 1.4 s with u_RL = 0.
BMS_ATTACK = {"delta_a": 12.0, "delta_i": -30.0, "onset": 0.0}


def require_external_input(fmu_path, model_description):
    try:
        check_model_description(model_description)
        external_mode(fmu_path)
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
        f"needs it as a Real input read by the core in the external defender mode")
    v = by_name[ACTION_INPUT]
    assert (v.causality, v.type) == ("input", "Real"), (v.causality, v.type)
    assert integer_codes(fmu_path)["defender.mode"].index(EXTERNAL) == external_mode(fmu_path) == 4


def rollout(env, seed, n=50, action_seed=1):
    rng = np.random.default_rng(action_seed)
    obs0, info0 = env.reset(seed=seed)
    trace = [obs0.copy()]
    rewards = []
    for _ in range(n):
        obs, reward, terminated, truncated, info = env.step(rng.uniform(-1, 1, size=1).astype(np.float32))
        trace.append(obs.copy())
        rewards.append(reward)
        if terminated or truncated:
            break
    return np.array(trace), np.array(rewards), info0


def test_spaces_are_normalised_and_finite(env):
    assert env.action_space == gymnasium.spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
    high = np.array(OBS_HIGH, dtype=np.float32)
    assert env.observation_space == gymnasium.spaces.Box(-high, high, shape=(2,), dtype=np.float32)
    assert np.all(np.isfinite(env.observation_space.low)) and np.all(np.isfinite(env.observation_space.high))


def test_actions_scale_onto_the_fmus_bounds(env):
    """a in [-1, 1] -> u_RL = a_min + (a + 1)(a_max - a_min)/2, clipped; the FMU holds exactly
    that value (its output u_rl), and action_of inverts it."""
    assert (env.a_min, env.a_max) == (-10.0, 10.0)
    env.reset(seed=0, options={"delta_a": 0.0, "delta_i": 0.0})
    for a, u in [(-1.0, -10.0), (1.0, 10.0), (0.0, 0.0), (0.25, 2.5), (-0.6, -6.0), (3.0, 10.0), (-7.0, -10.0)]:
        _, _, _, _, info = env.step(np.array([a], dtype=np.float32))
        assert info["action"] == pytest.approx(u, abs=1e-6) and info["u_rl"] == info["action"], (a, info)
        if abs(a) <= 1:
            assert env.action_of(u)[0] == pytest.approx(a, abs=1e-7)


def test_asymmetric_bounds_from_start_values(fmu_path, model_description):
    require_external_input(fmu_path, model_description)
    e = SecureCaevEnv(fmu_path, start_values={"defender.a_min": -4.0, "defender.a_max": 6.0})
    try:
        e.reset(seed=0)
        assert e.step(np.array([-1.0], dtype=np.float32))[4]["u_rl"] == -4.0
        assert e.step(np.array([0.0], dtype=np.float32))[4]["u_rl"] == 1.0
        assert e.step(np.array([1.0], dtype=np.float32))[4]["u_rl"] == 6.0
        assert e.action_of(0.0)[0] == pytest.approx(-0.2)
    finally:
        e.close()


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
        assert obs.shape == (2,) and env.observation_space.contains(obs), (k, obs)
        np.testing.assert_array_equal(obs, np.array([info["e"], info["r_v"]], dtype=np.float32))
        assert info["paper_reward"] == (10.0 if abs(info["e"]) <= 1.0 else -1000.0)
        assert reward == info["paper_reward"] * REWARD_SCALE
        assert info["time"] == pytest.approx(0.1 * (k + 1), abs=1e-9)
        assert info["u_rl"] == pytest.approx(10.0 * float(action[0]), abs=1e-5), (info["u_rl"], action)
        assert not terminated and not truncated, info
    again, info = env.reset()
    assert np.array_equal(again, obs0), (again, obs0)
    assert info["time"] == 0.0
    assert env.fmu.component == component, "reset must restore the FMU state, not re-instantiate"


def test_reward_scale_and_observation_clip(fmu_path, model_description):
    """reward = reward_scale x the paper's reward; the observation is the box's clip of the raw
    FMU outputs (here a box of 0.5 m and 0.5 m/s2 that an attacked run leaves)."""
    require_external_input(fmu_path, model_description)
    e = SecureCaevEnv(fmu_path, reward_scale=1.0, obs_high=(0.5, 0.5))
    try:
        e.reset(seed=0, options=BMS_ATTACK)
        clipped = 0
        for _ in range(10):
            obs, reward, terminated, truncated, info = e.step(e.action_of(0.0))
            assert reward == info["paper_reward"]
            raw = np.array([info["e"], info["r_v"]])
            np.testing.assert_array_equal(obs, np.clip(raw, -0.5, 0.5).astype(np.float32))
            clipped += int(np.any(np.abs(raw) > 0.5))
        assert clipped > 0, "the attack should leave the 0.5 box"
    finally:
        e.close()
    with pytest.raises(ValueError, match=r"obs_high .*two finite positive bounds"):
        SecureCaevEnv(fmu_path, obs_high=(np.inf, 1.0))


def test_same_seed_same_episode(env):
    a_obs, a_rew, a_info = rollout(env, seed=7)
    env.reset(seed=99)
    env.step(np.array([0.3], dtype=np.float32))
    b_obs, b_rew, b_info = rollout(env, seed=7)
    assert a_info == b_info
    assert np.array_equal(a_obs, b_obs) and np.array_equal(a_rew, b_rew)
    c_obs, _, c_info = rollout(env, seed=8)
    assert c_info["episode"] != a_info["episode"]


def test_episode_distribution_and_truncation(fmu_path, model_description):
    """Episodes are the trainer's distribution (its defaults: steps of |Δa| <= 10 m/s2 and
    |ΔI| <= 5 A on US06 from t = 0, onsets on the agent grid up to 10 s, about 10 % nominal);
    a forced step attack; truncation after max_episode_steps."""
    require_external_input(fmu_path, model_description)
    env = SecureCaevEnv(fmu_path, max_episode_steps=5)
    try:
        _, info = env.reset(seed=0)
        episodes = [info["episode"]] + [env.reset()[1]["episode"] for _ in range(199)]
        nominal = [e for e in episodes if not e["attack"]["delta_a"] and not e["attack"]["delta_i"]]
        assert 5 < len(nominal) < 45, len(nominal)
        assert all(e["leader"] == "us06" and e["time_offset"] == 0.0 for e in episodes)
        for e in episodes:
            for ch, bound in (("delta_a", 10.0), ("delta_i", 5.0)):
                for p in e["attack"][ch]:
                    assert p["kind"] == "step" and abs(p["magnitude"]) <= bound and 0 <= p.get("onset", 0) <= 10.0
                    assert abs(p.get("onset", 0) / 0.1 - round(p.get("onset", 0) / 0.1)) < 1e-9
        obs, info = env.reset(options={"delta_a": 10.0, "delta_i": -2.0, "onset": 0.0})
        attack = info["episode"]["attack"]
        assert (attack["delta_a"], attack["delta_i"]) == ([{"kind": "step", "magnitude": 10.0, "onset": 0.0}],
                                                          [{"kind": "step", "magnitude": -2.0, "onset": 0.0}])
        flags = [env.step(np.array([0.0], dtype=np.float32))[2:4] for _ in range(5)]
        assert flags == [(False, False)] * 4 + [(False, True)]
    finally:
        env.close()


def test_collision_terminates(env):
    env.reset(seed=0, options=BMS_ATTACK)
    for k in range(300):
        _, _, terminated, truncated, info = env.step(env.action_of(0.0))
        if terminated or truncated:
            break
    assert terminated and not truncated and info["d"] <= 0.0, info
    assert "fmu_error" not in info and info["time"] == pytest.approx(1.4, abs=1e-9), info


def test_log_categories_are_off_by_default(fmu_path, model_description, capfd, caplog):
    """The BMS attack engages the current window (the FMU's logBmsLimit warning, on at
    instantiation): nothing is logged or printed by default; with the category on, the warning
    reaches the logger secure_caev.fmu, still not stdout."""
    require_external_input(fmu_path, model_description)
    caplog.set_level(logging.DEBUG, logger="secure_caev.fmu")

    def run(**kw):
        e = SecureCaevEnv(fmu_path, **kw)
        try:
            e.reset(seed=0, options=BMS_ATTACK)
            for _ in range(5):
                e.step(e.action_of(0.0))
        finally:
            e.close()

    run()
    assert caplog.records == [] and capfd.readouterr() == ("", "")
    run(log_categories=["logBmsLimit"])
    messages = [r for r in caplog.records if r.name == "secure_caev.fmu"]
    assert messages and all(r.levelno == logging.WARNING for r in messages), messages
    assert "BMS current window engaged" in messages[0].getMessage() and "[logBmsLimit]" in messages[0].getMessage()
    assert capfd.readouterr().out == ""
    with pytest.raises(ValueError, match=r"'logBms' is not a log category of the FMU \(allowed: logEvents, .*logBmsLimit\)"):
        SecureCaevEnv(fmu_path, log_categories=["logBms"])


def test_refused_settings_name_what_is_allowed(env, fmu_path):
    with pytest.raises(ScenarioError, match=r"start_values: `cacc.hh` is not a parameter of the FMU "
                                            r"\(did you mean `cacc.h`\? allowed: cacc.h, cacc.kp, .*noise.seed"):
        SecureCaevEnv(fmu_path, start_values={"cacc.hh": 0.5})
    with pytest.raises(ScenarioError, match=r"`no.such` is not a parameter"):
        SecureCaevEnv(fmu_path, start_values={"no.such": 1})
    with pytest.raises(ScenarioError, match=r"`defender.mode` cannot be set here: the environment sets it to external"):
        SecureCaevEnv(fmu_path, start_values={"defender.mode": 1})
    with pytest.raises(ScenarioError, match=r"`cacc.h` = -1.0 is outside its range \[0, inf\]"):
        SecureCaevEnv(fmu_path, start_values={"cacc.h": -1.0})
    with pytest.raises(ScenarioError, match=r"external leader"):
        SecureCaevEnv(fmu_path, start_values={"leader.profile": "external"})
    with pytest.raises(ValueError, match=r"unknown option 'delta_A' \(allowed: delta_a, delta_i, onset, episode\)"):
        env.reset(options={"delta_A": 3.0})
    with pytest.raises(ValueError, match=r"onset = -1 must be finite and >= 0"):
        env.reset(options={"onset": -1})
    with pytest.raises(ValueError, match=r'delta_a = "x" must be a number'):
        env.reset(options={"delta_a": "x"})


def test_start_values_by_code_name_reach_the_fmu(fmu_path, model_description):
    require_external_input(fmu_path, model_description)
    by_name = {v.name: v.valueReference for v in model_description.modelVariables}
    e = SecureCaevEnv(fmu_path, start_values={"leader.profile": "udds", "cacc.h": 0.8})
    try:
        assert e.fmu.getInteger([by_name["leader.profile"]]) == [integer_codes(fmu_path)["leader.profile"].index("udds")]
        assert e.fmu.getReal([by_name["cacc.h"]]) == [0.8]
        assert e.fmu.getInteger([by_name["defender.mode"]]) == [external_mode(fmu_path)]
    finally:
        e.close()


def test_checkers_pass_without_warnings(env):
    """Gymnasium's env checker (and Stable-Baselines3's, where installed) warn about nothing."""
    from gymnasium.utils.env_checker import check_env

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, skip_render_check=True)
        try:
            from stable_baselines3.common.env_checker import check_env as sb3_check_env
        except ImportError:
            sb3_check_env = None
        if sb3_check_env is not None:
            sb3_check_env(env)
    assert [str(w.message) for w in caught] == []


def test_registered_as_secure_caev_v0(fmu_path, model_description):
    """gymnasium.make("SecureCaev-v0", fmu=...) builds the package's environment and runs an
    episode step with the action reaching the FMU."""
    require_external_input(fmu_path, model_description)
    assert secure_caev.ENV_ID == "SecureCaev-v0" and "SecureCaev-v0" in gymnasium.registry
    env = gymnasium.make("SecureCaev-v0", fmu=fmu_path, max_episode_steps=10)
    try:
        assert isinstance(env.unwrapped, SecureCaevEnv)
        obs, info = env.reset(seed=3, options={"delta_a": 0.0, "delta_i": 0.0, "onset": 0.0})
        obs, reward, terminated, truncated, info = env.step(np.array([0.25], dtype=np.float32))
        assert info["u_rl"] == 2.5 and info["time"] == pytest.approx(0.1)
        assert env.observation_space.contains(obs) and reward in (10.0 * REWARD_SCALE, -1000.0 * REWARD_SCALE)
    finally:
        env.close()


def test_default_fmu_is_the_packaged_one(fmu_path):
    """Without fmu=, the environment opens the FMU secure_caev.paths() names (the installed
    package's copy), whatever the working directory."""
    files = secure_caev.paths()
    env = gymnasium.make("SecureCaev-v0")
    try:
        from fmpy import read_model_description

        assert env.unwrapped.md.guid == read_model_description(str(files.fmu)).guid
        env.reset(seed=0)
        env.step(env.action_space.sample())
    finally:
        env.close()


def test_earlier_episode_keywords_still_work(fmu_path, model_description):
    """The keywords SecureCaev-v0 took before its episodes were the trainer's (delta_a_range,
    delta_i_range, onset_range, p_nominal; through gymnasium.make as well) draw the same
    episodes as the episodes fields they translate to, with a DeprecationWarning; the batched
    environment takes them too; what the trainer's distribution cannot draw is refused."""
    require_external_input(fmu_path, model_description)
    legacy = {"delta_a_range": (-4.0, 4.0), "delta_i_range": (-2.0, 2.0), "onset_range": (0.0, 5.0),
              "p_nominal": 0.2}
    fields = {"delta_a_max": 4.0, "delta_i_max": 2.0, "onset_max": 5.0, "p_onset_zero": 0.0, "p_nominal": 0.2}

    def draws(env, n=40):
        try:
            first = env.reset(seed=3)[1]["episode"]
            return json.loads(env.unwrapped.episodes_json), [first] + [env.reset()[1]["episode"] for _ in range(n - 1)]
        finally:
            env.close()

    with pytest.warns(DeprecationWarning, match=r"delta_a_range, delta_i_range, onset_range, p_nominal: the "
                                                r"earlier spelling of episodes=\{'delta_a_max': 4.0"):
        old = draws(gymnasium.make("SecureCaev-v0", fmu=fmu_path, max_episode_steps=5, **legacy))
    new = draws(SecureCaevEnv(fmu_path, max_episode_steps=5, episodes=fields))
    assert old == new
    onsets = [p.get("onset", 0.0) for e in new[1] for ch in ("delta_a", "delta_i") for p in e["attack"][ch]]
    assert onsets and all(0.0 < t <= 5.0 for t in onsets), onsets
    with pytest.warns(DeprecationWarning, match=r"^p_nominal: the earlier spelling of episodes=\{'p_nominal': 1.0\}"):
        vec = secure_caev.make_vec(2, fmu=fmu_path, max_episode_steps=5, p_nominal=1.0)
    try:
        assert json.loads(vec.episodes_json) == {"p_nominal": 1.0}
        vec.reset(seed=0)
        attacks = [vec.episode(i)["attack"] for i in range(2)]
        assert all(not a["delta_a"] and not a["delta_i"] for a in attacks), attacks
    finally:
        vec.close()
    with pytest.raises(ValueError, match=r"delta_a_range = \(-3, 5\): the episodes draw a magnitude ~ U\(0, m\) "
                                         r"with a random sign, the range \(-m, m\); give a symmetric range or "
                                         r"episodes=\{'delta_a_max': m\}"):
        SecureCaevEnv(fmu_path, delta_a_range=(-3.0, 5.0))
    with pytest.raises(ValueError, match=r"onset_range = \(1, 30\): the episodes draw onsets in \(0, onset_max\]"):
        SecureCaevEnv(fmu_path, onset_range=(1.0, 30.0))
    with pytest.raises(ValueError, match=r"delta_i_range = 5: must be a pair \(low, high\) of numbers"):
        SecureCaevEnv(fmu_path, delta_i_range=5)
    with pytest.raises(ValueError, match=r"episodes.p_nominal is also set by an earlier keyword"):
        SecureCaevEnv(fmu_path, episodes={"p_nominal": 0.5}, p_nominal=0.1)
