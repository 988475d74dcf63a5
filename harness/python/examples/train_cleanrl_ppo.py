"""CleanRL-style PPO (one file, PyTorch on the CPU; the structure and defaults of CleanRL's
``ppo_continuous_action.py``) on the batched native environment, then the learned defender, the
core's baseline and its oracle scored on the trainer's evaluation episodes.

    pip install "./harness/python[sb3]"          # torch (and SB3, for train_sb3_ppo.py --vec)
    python harness/python/examples/train_cleanrl_ppo.py --steps 500000 --out cleanrl.json

Training: ``--num-envs`` environments of ``secure_caev.make_vec`` (same-step autoreset, as
CleanRL's vector loop expects), rollouts of ``--num-steps`` per environment, GAE (γ 0.99,
λ 0.95), 10 epochs of 32 minibatches, clip 0.2, entropy 0, value coefficient 0.5, gradient norm
0.5, Adam 3e-4 annealed, observations and rewards as the environment returns them (its
``reward_scale``). Evaluation: the 48 deterministic episodes of the trainer's summary
(``secure_caev.vector_env.evaluate``, ``secure_caev._native.evaluation_episodes()``: Δa ∈ {−8, −4, 0, 4, 8, 10} m/s² × ΔI ∈
{−4, −2, 0, 4} A steps, onsets 0 and 5 s, US06 from its start), 300 agent steps each; per
defender the mean paper return per episode and the mean and worst min(d − d_r). The learned
policy acts with its mean action; the baseline and the oracle are the core's (the same plant,
``defender=…``). Exit status 0 when the learned defender beats u_RL = 0 on both means.
"""

import argparse
import json
import sys
import time

import numpy as np

import secure_caev
from secure_caev.vector_env import evaluate


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=500_000, help="agent steps (default 500000)")
    ap.add_argument("--num-envs", type=int, default=16)
    ap.add_argument("--num-steps", type=int, default=128, help="rollout length per environment")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    ap.add_argument("--fmu", help="an FMU whose description checks the start values (default: the package's)")
    ap.add_argument("--out", help="write the result as JSON here")
    a = ap.parse_args(argv)

    import torch
    import torch.nn as nn
    from torch.distributions.normal import Normal

    torch.set_num_threads(a.threads)
    torch.manual_seed(a.seed)
    np.random.seed(a.seed)
    kw = {} if a.fmu is None else {"fmu": a.fmu}
    envs = secure_caev.make_vec(a.num_envs, autoreset_mode="same_step", **kw)

    def layer(i, o, std=np.sqrt(2)):
        lin = nn.Linear(i, o)
        nn.init.orthogonal_(lin.weight, std)
        nn.init.constant_(lin.bias, 0.0)
        return lin

    class Agent(nn.Module):
        def __init__(self):
            super().__init__()
            self.critic = nn.Sequential(layer(2, 64), nn.Tanh(), layer(64, 64), nn.Tanh(), layer(64, 1, 1.0))
            self.actor_mean = nn.Sequential(layer(2, 64), nn.Tanh(), layer(64, 64), nn.Tanh(), layer(64, 1, 0.01))
            self.actor_logstd = nn.Parameter(torch.zeros(1, 1))

        def value(self, x):
            return self.critic(x)

        def act(self, x, action=None):
            mean = self.actor_mean(x)
            dist = Normal(mean, self.actor_logstd.expand_as(mean).exp())
            if action is None:
                action = dist.sample()
            return action, dist.log_prob(action).sum(1), dist.entropy().sum(1), self.critic(x)

    agent = Agent()
    opt = torch.optim.Adam(agent.parameters(), lr=3e-4, eps=1e-5)
    n, t_len = a.num_envs, a.num_steps
    batch = n * t_len
    minibatch = batch // 32
    iterations = max(1, a.steps // batch)
    obs_b = torch.zeros((t_len, n, 2))
    act_b = torch.zeros((t_len, n, 1))
    logp_b, rew_b, done_b, val_b = (torch.zeros((t_len, n)) for _ in range(4))

    t0 = time.perf_counter()
    next_obs = torch.tensor(envs.reset(seed=a.seed)[0])
    next_done = torch.zeros(n)
    for it in range(iterations):
        for g in opt.param_groups:
            g["lr"] = (1.0 - it / iterations) * 3e-4
        for t in range(t_len):
            obs_b[t], done_b[t] = next_obs, next_done
            with torch.no_grad():
                action, logp, _, value = agent.act(next_obs)
            val_b[t], act_b[t], logp_b[t] = value.flatten(), action, logp
            o, r, te, tr, _ = envs.step(action.numpy())
            rew_b[t] = torch.tensor(r, dtype=torch.float32)
            next_obs, next_done = torch.tensor(o), torch.tensor(te | tr, dtype=torch.float32)
        with torch.no_grad():
            next_value = agent.value(next_obs).flatten()
            adv = torch.zeros_like(rew_b)
            last = torch.zeros(n)
            for t in reversed(range(t_len)):
                nonterminal = 1.0 - (next_done if t == t_len - 1 else done_b[t + 1])
                nv = next_value if t == t_len - 1 else val_b[t + 1]
                delta = rew_b[t] + 0.99 * nv * nonterminal - val_b[t]
                last = delta + 0.99 * 0.95 * nonterminal * last
                adv[t] = last
            ret_b = adv + val_b
        b_obs, b_act = obs_b.reshape(-1, 2), act_b.reshape(-1, 1)
        b_logp, b_adv, b_ret = logp_b.reshape(-1), adv.reshape(-1), ret_b.reshape(-1)
        for _ in range(10):
            perm = torch.randperm(batch)
            for s in range(0, batch, minibatch):
                mb = perm[s:s + minibatch]
                _, newlogp, entropy, newv = agent.act(b_obs[mb], b_act[mb])
                ratio = (newlogp - b_logp[mb]).exp()
                mb_adv = (b_adv[mb] - b_adv[mb].mean()) / (b_adv[mb].std() + 1e-8)
                pg = torch.max(-mb_adv * ratio, -mb_adv * ratio.clamp(0.8, 1.2)).mean()
                v_loss = 0.5 * ((newv.flatten() - b_ret[mb]) ** 2).mean()
                loss = pg + 0.5 * v_loss
                opt.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(agent.parameters(), 0.5)
                opt.step()
    train_s = time.perf_counter() - t0
    envs.close()

    def policy(obs):
        with torch.no_grad():
            return agent.actor_mean(torch.tensor(obs)).numpy()

    steps = iterations * batch
    rows = {"ppo": evaluate(policy, fmu=a.fmu), **{k: evaluate(None, d, a.fmu) for k, d in
                                                   (("u_rl_zero", "off"), ("baseline", "baseline"), ("oracle", "oracle"))}}
    beats = (rows["ppo"]["mean_return"] > rows["u_rl_zero"]["mean_return"]
             and rows["ppo"]["mean_min_margin"] > rows["u_rl_zero"]["mean_min_margin"])
    result = {"steps": steps, "num_envs": n, "seed": a.seed, "train_seconds": round(train_s, 1),
              "steps_per_second": round(steps / train_s, 1), "torch": torch.__version__, **rows,
              "ppo_beats_zero": beats}
    print(f"CleanRL-style PPO, {steps} steps on {n} environments in {train_s:.0f} s ({steps / train_s:.0f} steps/s); "
          f"the trainer's {rows['ppo']['episodes']} evaluation episodes:")
    print(f"{'defender':<12} {'mean return':>12} {'mean min(d-d_r) [m]':>20} {'worst [m]':>10}")
    for name, r in rows.items():
        print(f"{name:<12} {r['mean_return']:>12.0f} {r['mean_min_margin']:>20.3f} {r['worst_min_margin']:>10.3f}")
    if a.out:
        with open(a.out, "w") as f:
            json.dump(result, f, indent=1)
    return 0 if beats else 1


if __name__ == "__main__":
    sys.exit(main())
