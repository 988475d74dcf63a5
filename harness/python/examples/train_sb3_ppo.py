"""Train Stable-Baselines3 PPO (CPU, its default hyperparameters, no wrappers) on
``SecureCaev-v0`` and compare the deterministic policy with u_RL ≡ 0 on seeded episodes.

    pip install "./harness/python[sb3]"
    python harness/python/examples/train_sb3_ppo.py --out sb3.json

Both policies run the same evaluation episodes (seeds ``--eval-seed`` … ``--eval-seed + 19``:
the same attack draws, the paper's reward, 300 agent steps). Printed and written to ``--out``
(JSON): for each policy the mean paper return per episode, the mean and the worst
min(d − d_r) of the episodes, collisions, and whether PPO beats u_RL ≡ 0 on both means.
The exit status is 0 when it does, 1 when it does not.

``--vec N`` trains on N environments of the batched native environment instead, through the
Stable-Baselines3 adapter (``secure_caev.sb3.SecureCaevSB3VecEnv``; the same plant and numbers,
stepped in Rust). Either way the result also scores the learned defender, u_RL ≡ 0, the core's
baseline and its oracle on the trainer's 48 evaluation episodes
(``secure_caev.vector_env.evaluate``) under ``evaluation_episodes``.
"""

import argparse
import json
import sys
import time

import gymnasium
import numpy as np

import secure_caev  # noqa: F401  (registers "SecureCaev-v0")


def episode(env, policy, seed):
    """(paper return, min(d - d_r), collided) of one episode."""
    obs, info = env.reset(seed=seed)
    ret, done = 0.0, False
    while not done:
        obs, _, terminated, truncated, info = env.step(policy(obs))
        ret += info["paper_reward"]
        done = terminated or truncated
    return ret, info["min_margin"], info["d"] <= 0.0


def evaluate(env, policy, seeds):
    rows = [episode(env, policy, s) for s in seeds]
    returns, margins, collided = map(np.array, zip(*rows))
    return {"mean_return": float(returns.mean()), "mean_min_margin": float(margins.mean()),
            "worst_min_margin": float(margins.min()), "collisions": int(collided.sum()),
            "returns": returns.tolist(), "min_margins": margins.tolist()}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--fmu", help="an FMU (default: the one the package carries)")
    ap.add_argument("--steps", type=int, default=100_000, help="PPO agent steps (default 100000)")
    ap.add_argument("--seed", type=int, default=0, help="PPO's seed (default 0)")
    ap.add_argument("--episodes", type=int, default=20, help="evaluation episodes (default 20)")
    ap.add_argument("--eval-seed", type=int, default=10_000, help="first evaluation seed (default 10000)")
    ap.add_argument("--reward-scale", type=float, help="the training environment's reward_scale "
                    "(default: the environment's, 1e-3); the evaluation reports the paper's reward")
    ap.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    ap.add_argument("--vec", type=int, default=0, help="train on N native environments (default 0: the FMPy env)")
    ap.add_argument("--out", help="write the result as JSON here")
    a = ap.parse_args(argv)

    import torch
    from stable_baselines3 import PPO

    torch.set_num_threads(a.threads)
    kw = {} if a.fmu is None else {"fmu": a.fmu}
    train_kw = kw if a.reward_scale is None else {**kw, "reward_scale": a.reward_scale}
    if a.vec:
        from secure_caev.sb3 import SecureCaevSB3VecEnv

        env = SecureCaevSB3VecEnv(a.vec, **train_kw)
        reward_scale = env.venv.reward_scale
    else:
        env = gymnasium.make("SecureCaev-v0", **train_kw)
        reward_scale = env.unwrapped.reward_scale
    model = PPO("MlpPolicy", env, seed=a.seed, device="cpu", verbose=0)
    t0 = time.perf_counter()
    model.learn(total_timesteps=a.steps)
    train_s = time.perf_counter() - t0

    eval_env = gymnasium.make("SecureCaev-v0", **kw)
    zero = eval_env.unwrapped.action_of(0.0)
    seeds = range(a.eval_seed, a.eval_seed + a.episodes)
    ppo = evaluate(eval_env, lambda o: model.predict(o, deterministic=True)[0], seeds)
    off = evaluate(eval_env, lambda o: zero, seeds)
    env.close()
    eval_env.close()
    from secure_caev.vector_env import evaluate

    fmu = a.fmu
    table = {"ppo": evaluate(lambda o: model.predict(o, deterministic=True)[0], fmu=fmu),
             **{k: evaluate(None, d, fmu) for k, d in (("u_rl_zero", "off"), ("baseline", "baseline"),
                                                          ("oracle", "oracle"))}}

    beats = ppo["mean_return"] > off["mean_return"] and ppo["mean_min_margin"] > off["mean_min_margin"]
    result = {"steps": a.steps, "seed": a.seed, "vec": a.vec, "eval_seeds": [seeds.start, seeds.stop - 1],
              "reward_scale": reward_scale, "evaluation_episodes": table,
              "train_seconds": round(train_s, 1), "steps_per_second": round(a.steps / train_s, 1),
              "torch": torch.__version__, "ppo": ppo, "u_rl_zero": off, "ppo_beats_zero": beats}
    print(f"PPO, {a.steps} steps in {train_s:.0f} s ({a.steps / train_s:.0f} steps/s), "
          f"{a.episodes} evaluation episodes (seeds {seeds.start}..{seeds.stop - 1}):")
    print(f"{'policy':<12} {'mean return':>12} {'mean min(d-d_r) [m]':>20} {'worst [m]':>10} {'collisions':>10}")
    for name, r in (("PPO", ppo), ("u_RL = 0", off)):
        print(f"{name:<12} {r['mean_return']:>12.0f} {r['mean_min_margin']:>20.3f} "
              f"{r['worst_min_margin']:>10.3f} {r['collisions']:>10}")
    print("PPO beats u_RL = 0 on both" if beats else "PPO does NOT beat u_RL = 0 on both")
    print(f"the trainer's {table['ppo']['episodes']} evaluation episodes:")
    for name, r in table.items():
        print(f"{name:<12} {r['mean_return']:>12.0f} {r['mean_min_margin']:>20.3f} "
              f"{r['worst_min_margin']:>10.3f} {r['collisions']:>10}")
    if a.out:
        with open(a.out, "w") as f:
            json.dump(result, f, indent=1)
    return 0 if beats else 1


if __name__ == "__main__":
    sys.exit(main())
