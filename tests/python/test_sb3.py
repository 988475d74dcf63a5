"""Stable-Baselines3 PPO trains on SecureCaev-v0 as it is: the committed example
harness/python/examples/train_sb3_ppo.py (PPO's default hyperparameters, CPU, 100 000 agent
steps; 181 s of CPU time on one core, BENCHMARKS.md) beats u_RL = 0 on the paper's reward and
on min(d - d_r) over the same 20 seeded episodes.

Slow: skipped unless pytest is given --run-slow, after `pip install "./harness/python[sb3]"`
into the venv that runs pytest (docs/PYTHON.md).
"""

import json
import subprocess
import sys

import pytest

from conftest import ROOT

EXAMPLE = ROOT / "harness" / "python" / "examples" / "train_sb3_ppo.py"


@pytest.mark.slow
def test_sb3_ppo_beats_u_rl_zero(fmu_path, tmp_path):
    try:
        import stable_baselines3  # noqa: F401
        import torch  # noqa: F401
    except ImportError as err:
        pytest.fail(f"{err}: install the sb3 extra (pip install \"./harness/python[sb3]\")", pytrace=False)
    out = tmp_path / "sb3.json"
    run = subprocess.run([sys.executable, str(EXAMPLE), "--fmu", fmu_path, "--out", str(out)],
                         capture_output=True, text=True, timeout=1800)
    assert run.returncode in (0, 1) and out.is_file(), run.stdout + run.stderr
    r = json.loads(out.read_text())
    ppo, zero = r["ppo"], r["u_rl_zero"]
    assert len(ppo["returns"]) == len(zero["returns"]) == 20 and r["eval_seeds"] == [10000, 10019]
    # u_RL = 0 scores the paper's reward: +10 or -1000 per agent step, 300 steps unless it collides.
    assert all(-300_000 <= x <= 3_000 and x % 10 == 0 for x in zero["returns"] + ppo["returns"])
    assert ppo["mean_return"] > zero["mean_return"], run.stdout
    assert ppo["mean_min_margin"] > zero["mean_min_margin"], run.stdout
    assert r["ppo_beats_zero"] and run.returncode == 0, run.stdout
