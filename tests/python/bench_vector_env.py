"""Agent steps per second of the batched native environment against N, beside SecureCaev-v0 over
FMPy and the core-limited rate, all in one run (BENCHMARKS.md, "Batched native environment").

    python tests/python/bench_vector_env.py [--repeats 5] [--threads 0] [--out bench.json]

Random actions (drawn beforehand, outside the timing). For each of REPEATS rounds, in turn:
- FMPy: SecureCaev-v0 over the packaged FMU (CAEV_FMU or the package's), one environment,
  1 000 agent steps (its resets included);
- batched: secure_caev.make_vec(N) for N = 1, 16, 256, 1024, enough steps for about 200 000
  agent steps (at least 20 vector steps; its autoresets included);
- core-limited: the core's own loop (N = 256 models advanced on the same pool, no Python,
  secure_caev._native.core_rate), the same agent steps.
Prints and writes the medians over the rounds; memory per environment is the resident-set
growth of building and resetting 1024 environments, divided by 1024.
"""

import argparse
import json
import os
import statistics
import time

import numpy as np

import secure_caev
from secure_caev import _native
from secure_caev.gym_env import SecureCaevEnv

NS = (1, 16, 256, 1024)


def rss_bytes():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def fmpy_rate(fmu, steps=1000):
    env = SecureCaevEnv(fmu)
    acts = np.random.default_rng(0).uniform(-1, 1, size=(steps, 1)).astype(np.float32)
    env.reset(seed=0)
    t0 = time.perf_counter()
    for a in acts:
        _, _, te, tr, _ = env.step(a)
        if te or tr:
            env.reset()
    dt = time.perf_counter() - t0
    env.close()
    return steps / dt


def vec_rate(n, threads, agent_steps=200_000):
    env = secure_caev.make_vec(n, threads=threads)
    steps = max(20, agent_steps // n)
    acts = np.random.default_rng(n).uniform(-1, 1, size=(steps, n, 1)).astype(np.float32)
    env.reset(seed=0)
    t0 = time.perf_counter()
    for a in acts:
        env.step(a)
    dt = time.perf_counter() - t0
    env.close()
    return steps * n / dt


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--threads", type=int, default=0, help="pool threads (0: one per core)")
    ap.add_argument("--out")
    a = ap.parse_args(argv)
    fmu = os.environ.get("CAEV_FMU") or str(secure_caev.paths().fmu)
    before = rss_bytes()
    big = secure_caev.make_vec(1024, threads=a.threads)
    big.reset(seed=0)
    per_env = (rss_bytes() - before) / 1024
    threads = big.threads
    big.close()
    del big
    rows = {"fmpy": [], "core": [], **{f"vec{n}": [] for n in NS}}
    for _ in range(a.repeats):
        rows["fmpy"].append(fmpy_rate(fmu))
        for n in NS:
            rows[f"vec{n}"].append(vec_rate(n, a.threads))
        rows["core"].append(_native.core_rate(256, 200_000 // 256, a.threads))
    med = {k: statistics.median(v) for k, v in rows.items()}
    result = {"threads": threads, "cpus": os.cpu_count(), "load_avg": os.getloadavg(), "repeats": a.repeats,
              "median_steps_per_s": med, "bytes_per_env": per_env, "all": rows}
    print(f"{threads} pool threads on {os.cpu_count()} CPUs, load {os.getloadavg()[0]:.1f}; medians of {a.repeats}")
    print(f"{'':<22} {'agent steps/s':>14} {'x FMPy':>8} {'/ core':>8}")
    for k, name in [("fmpy", "SecureCaev-v0 (FMPy)"), *[(f"vec{n}", f"make_vec({n})") for n in NS],
                    ("core", "core-limited")]:
        print(f"{name:<22} {med[k]:>14.0f} {med[k] / med['fmpy']:>8.1f} {med[k] / med['core']:>8.2f}")
    print(f"memory per environment: {per_env / 1024:.1f} KiB (RSS growth of 1024 environments)")
    if a.out:
        with open(a.out, "w") as f:
            json.dump(result, f, indent=1)


if __name__ == "__main__":
    main()
