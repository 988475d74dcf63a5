"""A Gymnasium environment over the SecureCaev FMU (FMI 2.0 Co-Simulation) through FMPy, made
to be trained on by RL libraries as they are (Stable-Baselines3 PPO with its defaults:
``harness/python/examples/train_sb3_ppo.py``).

    import gymnasium, secure_caev
    env = gymnasium.make("SecureCaev-v0")          # the FMU the package carries; fmu=PATH for another
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
"""

import json

import gymnasium
import numpy as np
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException

from secure_caev import _native
from secure_caev.episodes import (LEADER, OFFSET, OPTIONS, check_attack_ranges, episode_config, forced_options,
                                  leader_names, legacy_episodes)
from secure_caev.fmu import Instance
from secure_caev.model import Vocabulary
from secure_caev.runs import checked_start_values, integer_codes

ACTION_INPUT = "defender.u_rl"
# The name of the FMU's `defender.mode` code whose u_RL is the input ACTION_INPUT.
EXTERNAL = "external"
REQUIRED = ["e", "r_v", "d", "min_margin", "u_rl", "attack.delta_a", "attack.delta_i",
            "defender.mode", "defender.sample_time", "defender.a_min", "defender.a_max"]
# The observation box: |e| <= 100 m, |r_v| <= 100 m/s^2 (observations are clipped to it).
OBS_HIGH = (100.0, 100.0)
# The returned reward is the paper's times this (+0.01 / -1 per agent step).
REWARD_SCALE = 1e-3


def external_mode(fmu, model_description=None):
    """The FMU's `defender.mode` code named EXTERNAL (its documentation names the codes)."""
    modes = integer_codes(fmu).get("defender.mode", [])
    if EXTERNAL not in modes:
        raise RuntimeError(f"{fmu}: defender.mode has no code {EXTERNAL!r} (codes: {modes}); the "
                           f"environment needs the FMU's external defender, which reads {ACTION_INPUT}")
    return modes.index(EXTERNAL)


def check_model_description(md, action_input=ACTION_INPUT):
    """Raise a clear error if the FMU cannot be driven by an external agent."""
    by_name = {v.name: v for v in md.modelVariables}
    missing = [n for n in REQUIRED + [action_input] if n not in by_name]
    if missing:
        raise RuntimeError(
            f"the FMU's modelDescription.xml lacks {', '.join(missing)}; the external-agent "
            f"environment needs the input {action_input!r} and an external defender.mode "
            "(rebuild/pack the FMU from a tree that has it)")
    v = by_name[action_input]
    if v.causality != "input" or v.type != "Real":
        raise RuntimeError(f"{action_input} must be a Real input, is {v.type} {v.causality}")
    return by_name


class SecureCaevEnv(gymnasium.Env):
    """The paper's defender problem (docs/SPEC.md §7) over the FMU with its external defender
    (``defender.mode = external``): the agent's action is the FMU input ``defender.u_rl``.

    Spaces
        action       ``Box(-1, 1, (1,), float32)``; a ∈ [−1, 1] is scaled linearly onto
                     u_RL ∈ [a_min, a_max] (the FMU's ``defender.a_min``/``defender.a_max``,
                     [−10, 10] m/s² by default): u = a_min + (a + 1)·(a_max − a_min)/2, a
                     clipped to [−1, 1] first. The FMU reads u at the agent sample and holds it.
        observation  ``Box(-OBS_HIGH, OBS_HIGH, (2,), float32)``: [e, r_v], the FMU outputs spacing
                     error [m] and motion residual [m/s²], clipped to |e| ≤ 100 m,
                     |r_v| ≤ 100 m/s² (``obs_high``); ``info`` has them unclipped.
    Step
        one agent sample T_s = ``defender.sample_time`` (0.1 s), T_s / comm_step FMU steps
        of ``comm_step`` (0.01 s), the attack's value at each FMU step's start set before it.
    Reward
        ``reward_scale`` × the paper's reward (+10 if |e| ≤ 1 m after the step else −1000, the
        core's ``paper_reward``); ``reward_scale = 1e-3`` by default (+0.01 / −1), the scale at
        which Stable-Baselines3's default PPO learns. ``info["paper_reward"]`` is the paper's.
    Episode
        drawn by the trainer's code from ``episodes`` (the trainer's ``[env]`` episode fields,
        :mod:`secure_caev.episodes`; its defaults: US06 from t = 0, steps of |Δa| ≤ 10 m/s² and
        |ΔI| ≤ 5 A, onsets on the agent grid up to 10 s, 10 % nominal, 30 % one channel) with
        the stream ``reset(seed=s)`` seeds with s; ``reset(options=…)`` forces one
        (``delta_a``/``delta_i``/``onset`` steps, or a whole ``episode``); reset's
        ``info["episode"]`` and ``env.episode`` are it. Starts at t = 0 (the FMU state saved after initialization, restored by
        fmi2SetFMUstate; a new leader or start re-initializes the FMU by fmi2Reset). Ends
        ``terminated`` on a collision (d ≤ 0) or a step the FMU cannot complete
        (``info["fmu_error"]``; step() then needs a reset()), ``truncated`` after
        ``max_episode_steps`` agent steps (300 = 30 s, the paper's).
    Options
        ``start_values``: the FMU's parameters by dotted name (as in a scenario file; a code's
        name or number; checked against the declared range); ``defender.mode`` is the
        environment's own and refused. ``log_categories``: the FMU's log categories to switch
        on (all off by default; messages go to the logger ``secure_caev.fmu``).
        ``delta_a_range``, ``delta_i_range``, ``onset_range``, ``p_nominal``: the earlier
        spelling of ``episodes`` fields (:func:`secure_caev.episodes.legacy_episodes`).

    The batched native environment (:mod:`secure_caev.vector_env`) returns the same numbers,
    bit for bit, for the same seeds and actions.
    """

    metadata = {"render_modes": []}

    def __init__(self, fmu=None, max_episode_steps=300, comm_step=0.01, episodes=None,
                 reward_scale=REWARD_SCALE, obs_high=OBS_HIGH, start_values=None,
                 log_categories=(), action_input=ACTION_INPUT, delta_a_range=None, delta_i_range=None,
                 onset_range=None, p_nominal=None):
        super().__init__()
        episodes = legacy_episodes(episodes, delta_a_range, delta_i_range, onset_range, p_nominal)
        if fmu is None:
            from secure_caev.files import paths

            fmu = paths().fmu
        fmu_path = str(fmu)
        self.md = read_model_description(fmu_path)
        by_name = check_model_description(self.md, action_input)
        self.vr = {n: v.valueReference for n, v in by_name.items()}
        vocab = Vocabulary(self.md)
        codes = integer_codes(fmu_path)
        self.external_mode = external_mode(fmu_path)
        reserved = {"defender.mode": f"the environment sets it to {EXTERNAL} (code {self.external_mode}) so "
                                     f"that the agent's action is u_RL; other defenders run through "
                                     "secure_caev.runs or `caev simulate`"}
        start_values = checked_start_values(dict(start_values or {}), vocab, codes, "start_values", reserved)
        start = lambda n: float(start_values.get(n, by_name[n].start))  # noqa: E731

        self.h = comm_step
        self.sample_time = start("defender.sample_time")
        self.substeps = round(self.sample_time / comm_step)
        if self.substeps < 1 or abs(self.substeps * comm_step - self.sample_time) > 1e-12:
            raise ValueError(f"defender.sample_time {self.sample_time} is not a multiple of comm_step {comm_step}")
        self.a_min, self.a_max = start("defender.a_min"), start("defender.a_max")
        self.max_episode_steps = max_episode_steps
        self.episodes_json, self._values, self._base_offset = episode_config(episodes, start_values, codes)
        self._leaders = leader_names(codes)
        self._stream = _native.EpisodeStream(self.episodes_json, max_episode_steps, self.sample_time, 0)
        check_attack_ranges(self._stream.distribution, vocab)
        self._seeded = False
        self.reward_scale = float(reward_scale)
        self._vocab = vocab

        high = np.asarray(obs_high, dtype=np.float32)
        if high.shape != (2,) or not np.all(np.isfinite(high) & (high > 0)):
            raise ValueError(f"obs_high {obs_high!r}: need two finite positive bounds (|e| [m], |r_v| [m/s2])")
        self.observation_space = gymnasium.spaces.Box(-high, high, shape=(2,), dtype=np.float32)
        self.action_space = gymnasium.spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)

        self._vr_obs = [self.vr["e"], self.vr["r_v"]]
        self._vr_info = [self.vr["d"], self.vr["min_margin"], self.vr["u_rl"]]
        self._vr_attack = [self.vr["attack.delta_a"], self.vr["attack.delta_i"]]
        self._vr_action = [self.vr[action_input]]

        # One instance for the environment's lifetime; the state after initialization is kept
        # per leader and start (the first of `episodes.leaders` from the cycle's start here).
        self._instance = Instance(fmu_path, "caev_gym", log_categories, self.md)
        self.fmu = self._instance.slave
        self._key, self._state0 = None, None
        first = json.loads(self.episodes_json).get("leaders", ["us06"])[0]
        try:
            self._initialize((first, 0.0))
        except Exception:
            self._instance.close()
            raise
        self._k = 0          # communication steps since t = 0
        self._steps = 0      # agent steps in this episode
        self._failed = False
        self.episode = None
        self._attack = ([], [])

    def _initialize(self, key):
        """The FMU initialized for the leader and start `key` (kept if it already is)."""
        if key == self._key:
            return
        if self._state0 is not None:
            self.fmu.freeFMUstate(self._state0)
            self._state0, self._key = None, None
            self._instance.reset()
        leader, offset = key
        values = {**self._values, LEADER: self._leaders.index(leader), OFFSET: self._base_offset + offset}
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.setInteger([self.vr["defender.mode"]], [self.external_mode])
        for name, value in values.items():
            var = self._vocab.parameters[name]
            if var.type in ("Integer", "Enumeration"):
                self.fmu.setInteger([var.value_reference], [int(value)])
            elif var.type == "Boolean":
                self.fmu.setBoolean([var.value_reference], [bool(value)])
            else:
                self.fmu.setReal([var.value_reference], [float(value)])
        self.fmu.enterInitializationMode()
        self.fmu.setReal(self._vr_attack + self._vr_action, [0.0, 0.0, 0.0])
        self.fmu.exitInitializationMode()
        self._state0, self._key = self.fmu.getFMUstate(), key

    # -- scaling --------------------------------------------------------------------------
    def u_of(self, action):
        """u_RL [m/s2] of a normalised action in [-1, 1] (clipped first)."""
        a = float(np.clip(np.asarray(action, dtype=np.float64).reshape(-1)[0], -1.0, 1.0))
        return self.a_min + (a + 1.0) * 0.5 * (self.a_max - self.a_min)

    def action_of(self, u):
        """The normalised action whose u_RL is `u` (the inverse of u_of within the bounds)."""
        a = 2.0 * (float(u) - self.a_min) / (self.a_max - self.a_min) - 1.0
        return np.array([a], dtype=np.float32)

    # -- the attack's inputs --------------------------------------------------------------
    def _attack_at(self, k):
        """[Δa, ΔI] at the start of communication step k (computed per episode by the core's
        attack profiles, in blocks of one episode's steps)."""
        da, di = self._attack
        if k >= len(da):
            n = max(k + 1, len(da) + self.max_episode_steps * self.substeps)
            da, di = (a.tolist() for a in _native.attack_inputs(self.episode_json, n, self.h))
            self._attack = (da, di)
        return [da[k], di[k]]

    # -- gymnasium API --------------------------------------------------------------------
    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        forced = forced_options(options)
        if seed is not None:
            self._stream.seed(int(seed))
        elif not self._seeded:
            self._stream.seed(int(self.np_random.integers(2**63)))
        self._seeded = True
        self.episode_json = self._stream.next(forced)
        self.episode = json.loads(self.episode_json)
        self._initialize((self.episode["leader"], float(self.episode["time_offset"])))
        self.fmu.setFMUstate(self._state0)
        self._k, self._steps, self._failed = 0, 0, False
        self._attack = ([], [])
        raw = self.fmu.getReal(self._vr_obs)
        return self._observe(raw), self._info(raw, reward=None)

    def step(self, action):
        if self._failed:
            raise RuntimeError("the FMU could not complete the last step; call reset()")
        u = self.u_of(action)
        self.fmu.setReal(self._vr_action, [u])   # read by the core at this agent sample, then held
        error = None
        for _ in range(self.substeps):
            t = self._k * self.h
            self.fmu.setReal(self._vr_attack, self._attack_at(self._k))
            try:
                self.fmu.doStep(t, self.h)
            except FMICallException as err:
                reason = self._instance.last_failure
                error, self._failed = f"{err}{': ' + reason if reason else ''}", True
                break
            self._k += 1
        self._steps += 1
        raw = self.fmu.getReal(self._vr_obs)
        paper_reward = _native.paper_reward(raw[0])
        info = self._info(raw, reward=paper_reward, u=u)
        if error:
            info["fmu_error"] = error
        terminated = bool(error) or info["d"] <= 0.0
        truncated = self._steps >= self.max_episode_steps
        return self._observe(raw), paper_reward * self.reward_scale, terminated, truncated, info

    def _observe(self, raw):
        high = self.observation_space.high
        return np.clip(np.asarray(raw, dtype=np.float32), -high, high)

    def _info(self, raw, reward, u=None):
        d, min_margin, u_rl = self.fmu.getReal(self._vr_info)
        info = {"time": self._k * self.h, "e": raw[0], "r_v": raw[1], "d": d, "min_margin": min_margin,
                "u_rl": u_rl}
        if reward is None:
            info["episode"] = json.loads(self.episode_json)   # a copy: infos share no objects
        else:
            info["paper_reward"] = reward
            info["action"] = u
        return info

    def close(self):
        inst, self._instance = getattr(self, "_instance", None), None
        if inst is not None and inst.slave is not None:
            if self._state0 is not None:
                inst.slave.freeFMUstate(self._state0)
            inst.close()
            self.fmu = None
        super().close()
