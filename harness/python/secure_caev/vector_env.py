"""The batched environment: ``num_envs`` plants of the model core stepped together in Rust
(the package's native extension ``secure_caev._native``; a thread pool, the GIL released),
as a Gymnasium ``VectorEnv`` with the spaces, options, episodes and numbers of
``SecureCaev-v0``.

    import gymnasium, secure_caev
    envs = secure_caev.make_vec(256)      # or gymnasium.make_vec("SecureCaev-v0", num_envs=256)
    obs, info = envs.reset(seed=0)        # environment i draws the episodes SecureCaev-v0 draws
    obs, rewards, terminated, truncated, info = envs.step(envs.action_space.sample())

For the same seeds and actions the observations, rewards, terminations and truncations equal
``SecureCaev-v0``'s over the FMU bit for bit: ``reset(seed=s)`` seeds environment i as
``SecureCaev-v0``'s ``reset(seed=s + i)`` does (a list gives one seed per environment), and
every later episode is the next one of that stream, as a reset without a seed draws it.

Autoreset (``autoreset_mode``): ``"next_step"`` (Gymnasium's default) resets an environment
that ended in the step after, which returns its first observation, reward 0 and not done
(the action is ignored); ``"same_step"`` resets it in the step that ended it, which returns the
new episode's first observation and keeps the last one in ``info["final_obs"]`` (masked by
``info["_final_obs"]``), the semantics of Stable-Baselines3's vector environments
(:mod:`secure_caev.sb3`). ``info`` holds, per environment, the step's ``paper_reward`` and
the unclipped outputs ``e``, ``r_v``, ``d``, ``min_margin``, ``u_rl`` (of the episode that
ended, in a same-step reset), with ``_name`` masks as Gymnasium's vector infos have.

Options as ``SecureCaev-v0``'s: ``episodes`` (:mod:`secure_caev.episodes`), ``start_values``
(checked against the FMU's description the package carries, or ``fmu=``), ``max_episode_steps``,
``comm_step``, ``reward_scale``, ``obs_high``; ``reset(options=…)`` one options dict for all
environments or a list of one per environment. ``threads``: the pool's size (default: one per
core). ``defender``: ``"external"`` (the agent's action is u_RL) or a built-in defender of the
core (``"off"``, ``"baseline"``, ``"oracle"``, ``"ppo"``, ``"ppo_paper"``) that ignores the
action, to score it on the same episodes. ``delta_a_range``, ``delta_i_range``, ``onset_range``,
``p_nominal``: the earlier spelling of ``episodes`` fields, as ``SecureCaev-v0`` takes it. A step
that the model cannot complete ends its episode ``terminated`` with ``info["failed"]``; the next
reset starts a new one.
"""

import json

import gymnasium
import numpy as np
from fmpy import read_model_description
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from secure_caev import _native
from secure_caev.episodes import check_attack_ranges, episode_config, legacy_episodes
from secure_caev.gym_env import EXTERNAL, OBS_HIGH, REWARD_SCALE
from secure_caev.model import Vocabulary
from secure_caev.runs import checked_start_values, integer_codes

MODES = {"next_step": AutoresetMode.NEXT_STEP, "same_step": AutoresetMode.SAME_STEP}
INFO = ("paper_reward", "e", "r_v", "d", "min_margin", "u_rl", "failed")


class SecureCaevVecEnv(VectorEnv):
    """``num_envs`` SecureCaev-v0 environments stepped natively (module docstring)."""

    def __init__(self, num_envs, fmu=None, max_episode_steps=300, comm_step=0.01, episodes=None,
                 reward_scale=REWARD_SCALE, obs_high=OBS_HIGH, start_values=None,
                 autoreset_mode="next_step", threads=0, defender=EXTERNAL, render_mode=None,
                 delta_a_range=None, delta_i_range=None, onset_range=None, p_nominal=None):
        episodes = legacy_episodes(episodes, delta_a_range, delta_i_range, onset_range, p_nominal)
        if isinstance(autoreset_mode, AutoresetMode):
            autoreset_mode = {m: name for name, m in MODES.items()}.get(autoreset_mode, autoreset_mode)
        if autoreset_mode not in MODES:
            raise ValueError(f"autoreset_mode {autoreset_mode!r}: allowed {', '.join(MODES)}")
        if fmu is None:
            from secure_caev.files import paths

            fmu = paths().fmu
        md = read_model_description(str(fmu))
        vocab, codes = Vocabulary(md), integer_codes(str(fmu))
        reserved = {"defender.mode": f"the environment sets it to {EXTERNAL} so that the agent's action is u_RL"}
        values = checked_start_values(dict(start_values or {}), vocab, codes, "start_values", reserved)
        text, values, _ = episode_config(episodes, values, codes)
        high = np.asarray(obs_high, dtype=np.float32)
        if high.shape != (2,) or not np.all(np.isfinite(high) & (high > 0)):
            raise ValueError(f"obs_high {obs_high!r}: need two finite positive bounds (|e| [m], |r_v| [m/s2])")
        self._plant = _native.VecPlant(int(num_envs), [(k, float(v)) for k, v in values.items()], text,
                                       int(max_episode_steps), float(comm_step), float(reward_scale),
                                       (float(high[0]), float(high[1])), autoreset_mode, int(threads), defender)
        check_attack_ranges(self._plant.distribution, vocab)
        self.num_envs = int(num_envs)
        self.reward_scale = float(reward_scale)
        self.max_episode_steps = int(max_episode_steps)
        self.episodes_json = text
        self.metadata = {"render_modes": [], "autoreset_mode": MODES[autoreset_mode]}
        self.render_mode = render_mode
        self.single_observation_space = gymnasium.spaces.Box(-high, high, shape=(2,), dtype=np.float32)
        self.single_action_space = gymnasium.spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._all = np.ones(self.num_envs, dtype=bool)
        self._seeded = False

    @property
    def threads(self):
        return self._plant.threads

    def episode(self, i):
        """The current episode of environment i (the trainer's format, as ``info["episode"]``
        of SecureCaev-v0)."""
        return json.loads(self._plant.episode(i))

    def reset(self, *, seed=None, options=None):
        n = self.num_envs
        if seed is None:
            seeds = None if self._seeded else np.random.default_rng().integers(2**63, size=n).tolist()
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = [int(s) for s in seed]
            if len(seeds) != n:
                raise ValueError(f"reset(seed=...): {len(seeds)} seeds for {n} environments")
        if seeds is not None and min(seeds) < 0:
            raise ValueError("reset(seed=...): seeds must be >= 0")
        self._seeded = True
        if options:
            per_env = options if isinstance(options, (list, tuple)) else [options] * n
            options = json.dumps(list(per_env))
        out = self._plant.reset(seeds, options or None)
        return out[0], self._infos(out)

    def step(self, actions):
        a = np.ascontiguousarray(np.asarray(actions, dtype=np.float32).reshape(self.num_envs, -1)[:, 0])
        out = self._plant.step(a)
        return out[0], out[1], out[2], out[3], self._infos(out)

    def _infos(self, out):
        infos = {}
        for name, arr in zip(INFO, out[6:]):
            infos[name] = arr
            infos["_" + name] = self._all
        if self.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP:
            infos["final_obs"], infos["_final_obs"] = out[5], out[4]
        else:
            infos["_reset"] = out[4]
        return infos


def evaluate(act=None, defender=EXTERNAL, fmu=None):
    """A defender scored on the trainer's deterministic evaluation episodes (48 steps attacks
    on US06 from its start, ``_native.evaluation_episodes()``), 300 agent steps each: the
    policy ``act`` (observations (N, 2) -> actions (N, 1)) with ``defender="external"``, else
    the core's built-in ``defender``. An episode that ends early (a collision, or a step the
    model cannot complete) costs the paper's −1000 for each step left, as in the trainer's
    summary, so that ending it is never cheaper than staying unsafe. Returns the mean paper
    return per episode, the mean and worst min(d − d_r) [m] and the collisions."""
    episodes = json.loads(_native.evaluation_episodes())
    n = len(episodes)
    env = SecureCaevVecEnv(n, fmu=fmu, defender=defender, autoreset_mode="same_step")
    obs, _ = env.reset(seed=0, options=[{"episode": e} for e in episodes])
    ret, margin = np.zeros(n), np.full(n, np.inf)
    alive, collided = np.ones(n, dtype=bool), np.zeros(n, dtype=bool)
    for k in range(env.max_episode_steps):
        a = act(obs) if act is not None else np.zeros((n, 1), dtype=np.float32)
        obs, _, te, tr, info = env.step(a)
        ret += np.where(alive, info["paper_reward"], 0.0)
        ret += np.where(alive & te, -1000.0 * (env.max_episode_steps - k - 1), 0.0)
        margin = np.where(alive, np.minimum(margin, info["min_margin"]), margin)
        collided |= alive & te
        alive &= ~(te | tr)
    env.close()
    return {"mean_return": float(ret.mean()), "mean_min_margin": float(margin.mean()),
            "worst_min_margin": float(margin.min()), "collisions": int(collided.sum()), "episodes": n}


def make_vec(num_envs, **kw):
    """``num_envs`` SecureCaev-v0 environments stepped natively (:class:`SecureCaevVecEnv`)."""
    return SecureCaevVecEnv(num_envs, **kw)
