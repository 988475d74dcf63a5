"""The batched native environment as a Stable-Baselines3 ``VecEnv`` (the ``sb3`` extra):
SB3's algorithms take it as they take their own ``DummyVecEnv``/``SubprocVecEnv``.

    from stable_baselines3 import PPO
    from secure_caev.sb3 import SecureCaevSB3VecEnv
    env = SecureCaevSB3VecEnv(16)                 # keywords as secure_caev.make_vec
    PPO("MlpPolicy", env, device="cpu").learn(100_000)

It is :class:`secure_caev.vector_env.SecureCaevVecEnv` in its ``same_step`` autoreset mode,
which is SB3's: a step that ends an episode returns the next episode's first observation, the
last one in ``infos[i]["terminal_observation"]`` and ``infos[i]["TimeLimit.truncated"]`` for
a truncation. ``seed(s)`` seeds environment i with s + i for the next reset, as SB3 does.
"""

import numpy as np
from stable_baselines3.common.vec_env import VecEnv

from secure_caev.vector_env import SecureCaevVecEnv


class SecureCaevSB3VecEnv(VecEnv):
    def __init__(self, num_envs, **kw):
        if "autoreset_mode" in kw:
            raise ValueError("SecureCaevSB3VecEnv: the autoreset mode is SB3's (same_step)")
        self.venv = SecureCaevVecEnv(num_envs, autoreset_mode="same_step", **kw)
        super().__init__(num_envs, self.venv.single_observation_space, self.venv.single_action_space)
        self._actions = None

    def reset(self):
        seeds = None if any(s is None for s in self._seeds) else [int(s) for s in self._seeds]
        options = self._options if any(self._options) else None
        obs, _ = self.venv.reset(seed=seeds, options=options)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions):
        self._actions = actions

    def step_wait(self):
        obs, rewards, terminated, truncated, info = self.venv.step(self._actions)
        dones = terminated | truncated
        infos = [{} for _ in range(self.num_envs)]
        for i in np.flatnonzero(dones):
            infos[i]["terminal_observation"] = info["final_obs"][i]
            infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        return obs, rewards.astype(np.float32), dones, infos

    def close(self):
        self.venv.close()

    def get_attr(self, attr_name, indices=None):
        return [getattr(self.venv, attr_name)] * len(self._get_indices(indices))

    def set_attr(self, attr_name, value, indices=None):
        raise AttributeError(f"SecureCaevSB3VecEnv: the environments share their settings; `{attr_name}` "
                             "is set when constructing it")

    def env_method(self, method_name, *args, indices=None, **kwargs):
        raise AttributeError(f"SecureCaevSB3VecEnv: no per-environment method `{method_name}`: the "
                             "environments are Rust plants, not Python envs")

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False] * len(self._get_indices(indices))
