"""A Gymnasium environment over the SecureCaev FMU (FMI 2.0 Co-Simulation) through FMPy.

    import gymnasium, secure_caev
    env = gymnasium.make("SecureCaev-v0", fmu="dist/SecureCaev.fmu")
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

The paper's defender problem (docs/SPEC.md §7):
  observation  [e, r_v]        FMU outputs: spacing error [m], motion residual [m/s2]
  action       u_RL in [a_min, a_max] = [-10, 10] m/s2, into the FMU input `defender.u_rl`
               with `defender.mode = 4` (external: the core reads the input at every agent
               sample and holds it, zero-order hold)
  agent step   T_s = `defender.sample_time` (0.1 s) = T_s / comm_step FMU doSteps of 0.01 s
  reward       +10 if |e| <= 1 m else -1000 (the paper's; also info["paper_reward"]);
               reward_scale multiplies the returned reward only
  episode      an attack scenario drawn from the seeded np_random: with probability
               p_nominal no attack, else steps delta_a ~ U[-12, 12] m/s2 and delta_i ~ U[-30, 30] A
               from onset ~ U[0, 30] s (inputs `attack.delta_a`, `attack.delta_i`, set before every
               doStep); truncated after max_episode_steps agent steps (300 = the paper's);
               terminated on a collision (d <= 0) or when the FMU cannot complete a step
               (fmi2Discard/Error; info["fmu_error"]).
  reset        restores the FMU state saved right after initialization (fmi2GetFMUstate once,
               fmi2SetFMUstate on every reset); the instance is never re-created.
  options      reset(options={"delta_a": .., "delta_i": .., "onset": ..}) forces a scenario.
"""

import shutil
import tempfile

import gymnasium
import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from secure_caev.model import Vocabulary

ACTION_INPUT = "defender.u_rl"
EXTERNAL_MODE = 4
REQUIRED = ["e", "r_v", "d", "min_margin", "u_rl", "attack.delta_a", "attack.delta_i",
            "defender.mode", "defender.sample_time", "defender.a_min", "defender.a_max"]


def check_model_description(md, action_input=ACTION_INPUT, defender_mode=EXTERNAL_MODE):
    """Raise a clear error if the FMU cannot be driven by an external agent."""
    by_name = {v.name: v for v in md.modelVariables}
    missing = [n for n in REQUIRED + [action_input] if n not in by_name]
    if missing:
        raise RuntimeError(
            f"the FMU's modelDescription.xml lacks {', '.join(missing)}; the external-agent "
            f"environment needs the input {action_input!r} with defender.mode = {defender_mode} "
            "(rebuild/pack the FMU from a tree that has it)")
    v = by_name[action_input]
    if v.causality != "input" or v.type != "Real":
        raise RuntimeError(f"{action_input} must be a Real input, is {v.type} {v.causality}")
    mode = by_name["defender.mode"]
    if mode.max is not None and int(mode.max) < defender_mode:
        raise RuntimeError(f"defender.mode allows at most {mode.max}; external mode {defender_mode} is missing")
    return by_name


class SecureCaevEnv(gymnasium.Env):
    metadata = {"render_modes": []}

    def __init__(self, fmu="dist/SecureCaev.fmu", max_episode_steps=300, comm_step=0.01,
                 delta_a_range=(-12.0, 12.0), delta_i_range=(-30.0, 30.0), onset_range=(0.0, 30.0),
                 p_nominal=0.1, reward_scale=1.0, start_values=None,
                 action_input=ACTION_INPUT, defender_mode=EXTERNAL_MODE):
        super().__init__()
        fmu_path = str(fmu)
        self.md = read_model_description(fmu_path)
        by_name = check_model_description(self.md, action_input, defender_mode)
        self.vr = {n: v.valueReference for n, v in by_name.items()}
        start_values = dict(start_values or {})
        start = lambda n: float(start_values.get(n, by_name[n].start))  # noqa: E731

        self.h = comm_step
        self.sample_time = start("defender.sample_time")
        self.substeps = round(self.sample_time / comm_step)
        if self.substeps < 1 or abs(self.substeps * comm_step - self.sample_time) > 1e-12:
            raise ValueError(f"defender.sample_time {self.sample_time} is not a multiple of comm_step {comm_step}")
        self.a_min, self.a_max = start("defender.a_min"), start("defender.a_max")
        self.max_episode_steps = max_episode_steps
        self.delta_a_range, self.delta_i_range, self.onset_range = delta_a_range, delta_i_range, onset_range
        vocab = Vocabulary(self.md)
        for name, (lo, hi) in (("attack.delta_a", delta_a_range), ("attack.delta_i", delta_i_range)):
            var = vocab.inputs[name]
            if not (var.in_range(lo) and var.in_range(hi)):
                raise ValueError(f"the attack range [{lo:g}, {hi:g}] of {name} is outside the FMU's declared "
                                 f"range {var.range_text()}")
        self.p_nominal, self.reward_scale = p_nominal, reward_scale

        self.observation_space = gymnasium.spaces.Box(-np.inf, np.inf, shape=(2,), dtype=np.float64)
        self.action_space = gymnasium.spaces.Box(self.a_min, self.a_max, shape=(1,), dtype=np.float32)

        self._vr_obs = [self.vr["e"], self.vr["r_v"]]
        self._vr_info = [self.vr["d"], self.vr["min_margin"], self.vr["u_rl"]]
        self._vr_attack = [self.vr["attack.delta_a"], self.vr["attack.delta_i"]]
        self._vr_action = [self.vr[action_input]]

        # One instance for the environment's lifetime; its post-initialization state is kept.
        self._unzipdir = extract(fmu_path, tempfile.mkdtemp(prefix="caev_gym_"))
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self._unzipdir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName="caev_gym")
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.setInteger([self.vr["defender.mode"]], [defender_mode])
        for name, value in start_values.items():
            var = by_name[name]
            if var.type in ("Integer", "Enumeration"):
                self.fmu.setInteger([var.valueReference], [int(value)])
            elif var.type == "Boolean":
                self.fmu.setBoolean([var.valueReference], [bool(value)])
            else:
                self.fmu.setReal([var.valueReference], [float(value)])
        self.fmu.enterInitializationMode()
        self.fmu.setReal(self._vr_attack + self._vr_action, [0.0, 0.0, 0.0])
        self.fmu.exitInitializationMode()
        self._state0 = self.fmu.getFMUstate()
        self._k = 0          # communication steps since t = 0
        self._steps = 0      # agent steps in this episode
        self._failed = False
        self.scenario = {"delta_a": 0.0, "delta_i": 0.0, "onset": 0.0}

    # -- scenario -------------------------------------------------------------------------
    def _draw_scenario(self):
        rng = self.np_random
        if rng.random() < self.p_nominal:
            return {"delta_a": 0.0, "delta_i": 0.0, "onset": 0.0}
        return {"delta_a": float(rng.uniform(*self.delta_a_range)),
                "delta_i": float(rng.uniform(*self.delta_i_range)),
                "onset": float(rng.uniform(*self.onset_range))}

    def _attack_at(self, t):
        s = self.scenario
        return [s["delta_a"], s["delta_i"]] if t >= s["onset"] else [0.0, 0.0]

    # -- gymnasium API --------------------------------------------------------------------
    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.fmu.setFMUstate(self._state0)
        self._k, self._steps, self._failed = 0, 0, False
        scenario = self._draw_scenario()
        if options:
            scenario.update({k: float(v) for k, v in options.items() if k in scenario})
        self.scenario = scenario
        obs = np.array(self.fmu.getReal(self._vr_obs), dtype=np.float64)
        return obs, self._info(reward=None)

    def step(self, action):
        if self._failed:
            raise RuntimeError("the FMU could not complete the last step; call reset()")
        u = float(np.clip(np.asarray(action, dtype=np.float64).reshape(-1)[0], self.a_min, self.a_max))
        self.fmu.setReal(self._vr_action, [u])   # read by the core at this agent sample, then held
        error = None
        for _ in range(self.substeps):
            t = self._k * self.h
            self.fmu.setReal(self._vr_attack, self._attack_at(t))
            try:
                self.fmu.doStep(t, self.h)
            except FMICallException as err:
                error, self._failed = str(err), True
                break
            self._k += 1
        self._steps += 1
        obs = np.array(self.fmu.getReal(self._vr_obs), dtype=np.float64)
        paper_reward = 10.0 if abs(obs[0]) <= 1.0 else -1000.0
        info = self._info(reward=paper_reward, u=u)
        if error:
            info["fmu_error"] = error
        terminated = bool(error) or info["d"] <= 0.0
        truncated = self._steps >= self.max_episode_steps
        return obs, paper_reward * self.reward_scale, terminated, truncated, info

    def _info(self, reward, u=None):
        d, min_margin, u_rl = self.fmu.getReal(self._vr_info)
        info = {"time": self._k * self.h, "d": d, "min_margin": min_margin, "u_rl": u_rl, **self.scenario}
        if reward is not None:
            info["paper_reward"] = reward
            info["action"] = u
        return info

    def close(self):
        fmu, self.fmu = getattr(self, "fmu", None), None
        if fmu is not None:
            fmu.freeFMUstate(self._state0)
            fmu.freeInstance()
            shutil.rmtree(self._unzipdir, ignore_errors=True)
        super().close()
