"""The batched native environment (secure_caev.make_vec, the package's Rust extension) against
SecureCaev-v0 over the FMU with FMPy: for the same seeds and actions the observations, rewards,
terminations and truncations are equal bit for bit, on every built-in leader and attack shape,
through seeded draws and Gymnasium's autoreset; and what it refuses.
"""

import gymnasium
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import secure_caev
from secure_caev.gym_env import SecureCaevEnv
from secure_caev.vector_env import SecureCaevVecEnv

LEADERS = ["us06", "udds", "hwfet", "constant"]
SHAPES = {
    "step": lambda m: {"kind": "step", "magnitude": m, "onset": 1.0},
    "ramp": lambda m: {"kind": "ramp", "slope": m / 3.0, "onset": 0.5, "limit": abs(m)},
    "sine": lambda m: {"kind": "sine", "amplitude": m, "frequency": 0.3, "phase": 0.4, "onset": 0.2},
    "pulse": lambda m: {"kind": "pulse", "amplitude": m, "period": 4.0, "width": 1.5, "onset": 0.0, "end": 9.0},
}
# Every profile kind on both channels, episodes from every built-in leader and several starts.
RICH = {"leaders": LEADERS, "time_offset_max": 60.0, "p_ramp": 0.25, "p_sine": 0.25, "p_pulse": 0.25,
        "p_attack_end": 0.5, "delta_a_max": 12.0, "delta_i_max": 30.0}


def cases():
    """(name, episode): every leader x every shape (Δa and ΔI of that shape; the constant
    leader also at a start of 40 s), and one that collides."""
    out = []
    for k, leader in enumerate(LEADERS):
        for j, (shape, make) in enumerate(SHAPES.items()):
            sign = 1.0 if (j + k) % 2 == 0 else -1.0
            attack = {"delta_a": [make(6.0 * sign)], "delta_i": [make(-4.0 * sign)]}
            offset = 40.0 if leader in ("udds", "constant") and shape == "sine" else 0.0
            out.append((f"{leader}-{shape}", {"leader": leader, "time_offset": offset, "attack": attack}))
    out.append(("collision", {"leader": "us06", "time_offset": 0.0, "attack": {
        "delta_a": [{"kind": "step", "magnitude": 12.0}], "delta_i": [{"kind": "step", "magnitude": -30.0}]}}))
    return out


def actions(n_steps, n_envs, seed=1):
    return np.random.default_rng(seed).uniform(-1, 1, size=(n_steps, n_envs, 1)).astype(np.float32)


def fmu_rollout(env, acts, reset_kw):
    """obs (steps + 1, 2), rewards, terminated, truncated of one episode of the FMU env."""
    obs, _ = env.reset(**reset_kw)
    o, r, te, tr = [obs], [], [], []
    for a in acts:
        obs, reward, terminated, truncated, _ = env.step(a)
        o.append(obs), r.append(reward), te.append(terminated), tr.append(truncated)
        if terminated or truncated:
            break
    return np.array(o), np.array(r), np.array(te), np.array(tr)


def test_bitwise_equal_to_the_fmu_env_on_every_leader_and_attack_shape(fmu_path):
    steps = 120
    named = cases()
    venv = SecureCaevVecEnv(len(named), fmu=fmu_path, max_episode_steps=steps)
    acts = actions(steps, len(named))
    obs0, _ = venv.reset(seed=0, options=[{"episode": ep} for _, ep in named])
    forced = [venv.episode(i) for i in range(len(named))]
    v_obs, v_rew, v_te, v_tr = [obs0], [], [], []
    for a in acts:
        obs, rew, te, tr, _ = venv.step(a)
        v_obs.append(obs), v_rew.append(rew), v_te.append(te), v_tr.append(tr)
    v_obs, v_rew, v_te, v_tr = map(np.array, (v_obs, v_rew, v_te, v_tr))
    env = SecureCaevEnv(fmu_path, max_episode_steps=steps)
    try:
        ended_early = 0
        for i, (name, ep) in enumerate(named):
            assert (forced[i]["leader"], forced[i]["time_offset"]) == (ep["leader"], ep["time_offset"])
            o, r, te, tr = fmu_rollout(env, acts[:, i], {"seed": 0, "options": {"episode": ep}})
            n = len(r)
            assert env.episode == forced[i], name
            # Bitwise: the float32 observations' and float64 rewards' bytes.
            assert o.tobytes() == v_obs[: n + 1, i].tobytes(), name
            assert r.tobytes() == v_rew[:n, i].tobytes(), name
            assert (te == v_te[:n, i]).all() and (tr == v_tr[:n, i]).all(), name
            ended_early += n < steps
            assert np.abs(o[1:]).max() > 0.05, f"{name}: the attack moves the observation"
        assert ended_early >= 1, "the colliding case terminates"
    finally:
        env.close()
        venv.close()


def test_seeded_episodes_and_next_step_autoreset_equal_the_fmu_env(fmu_path):
    """reset(seed=s) gives environment i the episodes SecureCaev-v0 draws after reset(seed=s+i),
    and Gymnasium's next-step autoreset: the step after an episode ends returns the next
    episode's first observation, reward 0, not done."""
    n_envs, steps, horizon = 3, 15, 50
    venv = SecureCaevVecEnv(n_envs, fmu=fmu_path, max_episode_steps=steps, episodes=RICH)
    assert venv.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    acts = actions(horizon, n_envs, seed=2)
    trace = [venv.reset(seed=100)[0]]
    episodes = [[venv.episode(i)] for i in range(n_envs)]
    for a in acts:
        obs, rew, te, tr, info = venv.step(a)
        trace.append((obs, rew, te, tr, info["_reset"].copy()))
        for i in np.flatnonzero(info["_reset"]):
            episodes[i].append(venv.episode(i))
    env = SecureCaevEnv(fmu_path, max_episode_steps=steps, episodes=RICH)
    try:
        for i in range(n_envs):
            obs, _ = env.reset(seed=100 + i)
            assert obs.tobytes() == trace[0][i].tobytes()
            seen, ended = [env.episode], False
            for t, a in enumerate(acts):
                v_obs, v_rew, v_te, v_tr, v_reset = (x[i] for x in trace[t + 1])
                if ended:
                    obs, _ = env.reset()
                    seen.append(env.episode)
                    assert v_reset and (v_rew, v_te, v_tr) == (0.0, False, False)
                    assert obs.tobytes() == v_obs.tobytes()
                    ended = False
                    continue
                obs, rew, te, tr, _ = env.step(a[i])
                assert not v_reset
                assert obs.tobytes() == v_obs.tobytes() and np.float64(rew).tobytes() == v_rew.tobytes()
                assert (te, tr) == (v_te, v_tr)
                ended = te or tr
            assert seen == episodes[i]
        kinds = {p["kind"] for eps in episodes for e in eps for p in e["attack"]["delta_a"] + e["attack"]["delta_i"]}
        assert len(kinds) >= 3 and len({e["leader"] for eps in episodes for e in eps}) >= 2, episodes
    finally:
        env.close()
        venv.close()


def test_same_step_autoreset_keeps_the_final_observation(fmu_path):
    acts = actions(12, 4, seed=3)

    def run(mode):
        v = SecureCaevVecEnv(4, fmu=fmu_path, max_episode_steps=5, episodes=RICH, autoreset_mode=mode)
        out = [v.reset(seed=9)[0]]
        for a in acts:
            obs, rew, te, tr, info = v.step(a)
            out.append((obs.copy(), rew, te | tr, info))
        return out

    nxt, same = run("next_step"), run(AutoresetMode.SAME_STEP)
    # Step 5 ends every episode: same-step returns the next episode's first observation and the
    # final one in info; next-step returns the final one and, at step 6, that first observation.
    obs5, rew5, done5, info5 = same[5]
    assert done5.all() and info5["_final_obs"].all()
    assert info5["final_obs"].tobytes() == nxt[5][0].tobytes() and rew5.tobytes() == nxt[5][1].tobytes()
    assert obs5.tobytes() == nxt[6][0].tobytes() and (nxt[6][1] == 0).all() and not nxt[6][2].any()
    assert np.abs(obs5).max() < 1e-9, "an episode starts at rest behind its leader"
    assert not same[6][3]["_final_obs"].any()


def test_seeds_reproduce_and_make_vec_is_registered(fmu_path):
    venv = gymnasium.make_vec("SecureCaev-v0", num_envs=4, vectorization_mode="vector_entry_point",
                              fmu=fmu_path, max_episode_steps=30)
    assert isinstance(venv.unwrapped, SecureCaevVecEnv) and venv.num_envs == 4
    assert venv.single_action_space == gymnasium.spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
    assert venv.observation_space.shape == (4, 2) and venv.action_space.shape == (4, 1)
    acts = actions(30, 4, seed=4)

    def run(seed):
        obs = [venv.reset(seed=seed)[0]]
        obs += [venv.step(a)[0] for a in acts]
        return np.array(obs)

    a = run(11)
    assert np.array_equal(a, run(11)) and not np.array_equal(a, run(12))
    assert venv.observation_space.contains(a[-1])
    venv.close()
    v = secure_caev.make_vec(2, fmu=fmu_path, threads=1)
    assert v.threads == 1
    v.close()


def test_refused_settings_name_what_is_allowed(fmu_path):
    v = SecureCaevVecEnv(2, fmu=fmu_path)
    with pytest.raises(ValueError, match=r"unknown option 'delta_A' \(allowed: delta_a, delta_i, onset, episode\)"):
        v.reset(options={"delta_A": 3.0})
    with pytest.raises(ValueError, match=r"onset = -1 must be finite and >= 0"):
        v.reset(options={"onset": -1})
    with pytest.raises(ValueError, match=r"episode.leader: `external`"):
        v.reset(options={"episode": {"leader": "external", "time_offset": 0, "attack": {}}})
    with pytest.raises(ValueError, match=r"3 seeds for 2 environments"):
        v.reset(seed=[1, 2, 3])
    with pytest.raises(ValueError, match=r"`structure` is the trainer's"):
        SecureCaevVecEnv(2, fmu=fmu_path, episodes={"structure": "incremental-odd"})
    with pytest.raises(ValueError, match=r"unknown field `delta_b_max`"):
        SecureCaevVecEnv(2, fmu=fmu_path, episodes={"delta_b_max": 1.0})
    with pytest.raises(ValueError, match=r"autoreset_mode 'sometimes'"):
        SecureCaevVecEnv(2, fmu=fmu_path, autoreset_mode="sometimes")
    with pytest.raises(ValueError, match=r"disagree"):
        SecureCaevVecEnv(2, fmu=fmu_path, start_values={"leader.profile": "udds"}, episodes={"leaders": ["us06"]})
    # The trainer's plant-model mismatch, noise and further channels are refused, never ignored.
    for field in ("mismatch", "noise_max", "p_extra_surface"):
        with pytest.raises(ValueError, match=rf"episodes.{field} = 0.1: the environments run the exact model"):
            SecureCaevVecEnv(2, fmu=fmu_path, episodes={field: 0.1})
    with pytest.raises(ValueError, match=r"episode: speed = 3, noise = 0.*exact model"):
        v.reset(options={"episode": {"leader": "us06", "time_offset": 0, "speed": 3.0, "attack": {}}})
    with pytest.raises(ValueError, match=r"num_envs must be >= 1"):
        SecureCaevVecEnv(0, fmu=fmu_path)
    v.close()
