"""The FMPy attack sweep (secure_caev.sweep) for the oracle defender, against `caev sweep` and physics.

Definition shared with `caev sweep`: US06, 600 s, step attack from t = 0, communication step 0.01 s,
safe iff the final min_margin = min(d - d_r) >= 0 (checked as >= -1e-6 m, caev's round-off
allowance), a run the FMU cannot finish is not safe, bisection to 0.01 (lo safe, hi unsafe).
If target/release/caev exists and has the `sweep` subcommand, its thresholds.csv is compared to 0.05.
"""

import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description

from secure_caev.sweep import CHANNELS, Sweeper, threshold

ROOT = Path(__file__).resolve().parents[2]
CAEV = ROOT / "target" / "release" / "caev"

_cache = {}


def fmpy_threshold(fmu_path, channel, defender, **kw):
    key = (channel, defender, tuple(sorted(kw.items())))
    if key not in _cache:
        t0 = time.perf_counter()
        value, at_upper, runs = threshold(fmu_path, channel, defender, **kw)
        wall = time.perf_counter() - t0
        print(f"\nFMPy sweep {defender}/{channel} {kw or ''}: threshold {'>= ' if at_upper else ''}{value:.4f} "
              f"({runs} runs, {wall:.2f} s wall)")
        _cache[key] = (value, at_upper)
    return _cache[key]


def caev_has_sweep():
    if not CAEV.is_file():
        return False
    out = subprocess.run([str(CAEV), "--help"], capture_output=True, text=True)
    return re.search(r"^\s+sweep\b", out.stdout, re.M) is not None


def caev_threshold(fmu_path, channel, defender, out_dir):
    """(value, at_upper) from `caev sweep FMU --channel C --defender D --out DIR` -> DIR/thresholds.csv."""
    help_text = subprocess.run([str(CAEV), "sweep", "--help"], capture_output=True, text=True).stdout
    arg = channel.replace("_", "-") if channel.replace("_", "-") in help_text else channel  # clap spells delta-a
    t0 = time.perf_counter()
    out = subprocess.run([str(CAEV), "sweep", str(fmu_path), "--channel", arg, "--defender", defender,
                          "--out", str(out_dir)], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, f"caev sweep failed ({out.returncode}):\n{out.stdout}\n{out.stderr}"
    print(f"caev sweep {defender}/{channel}: {time.perf_counter() - t0:.2f} s wall")
    lines = (Path(out_dir) / "thresholds.csv").read_text().splitlines()
    assert lines[0].strip() == "defender,channel,threshold", lines[0]
    for line in lines[1:]:
        d, c, v = [x.strip().strip('"') for x in line.split(",", 2)]
        if (d, c) == (defender, channel):
            if v == "unsafe at 0":
                return float("nan"), False
            number = re.search(r"[-+]?\d+(\.\d*)?([eE][-+]?\d+)?", v)
            assert number, f"unparsable threshold {v!r}"
            return float(number.group(0)), v.startswith((">", "\u2265"))
    raise AssertionError(f"no row {defender},{channel} in {lines}")


def compare_with_caev(fmu_path, channel, defender, value, at_upper, tmp_path):
    if not caev_has_sweep():
        print(f"({CAEV} missing or without `sweep`: no comparison with the Rust side)")
        return
    ref, ref_at_upper = caev_threshold(fmu_path, channel, defender, tmp_path / "caev")
    print(f"caev sweep {defender}/{channel}: {ref} (FMPy {value})")
    assert at_upper == ref_at_upper, f"FMPy {value} (at upper end: {at_upper}) vs caev {ref} ({ref_at_upper})"
    assert abs(value - ref) <= 0.05, f"FMPy threshold {value} vs caev sweep {ref} ({defender}/{channel})"


def test_oracle_delta_a_threshold_is_the_action_limit(fmu_path, tmp_path):
    value, at_upper = fmpy_threshold(fmu_path, "delta_a", "oracle")
    assert not at_upper
    # Physics: the oracle cancels delta_a exactly while |u_RL| <= 10 and saturates at -10 beyond;
    # at US06's initial standstill any uncancelled positive net disturbance gives
    # e = -(net)/k_p < 0 with w = 0, i.e. d < d_r. So the true threshold is exactly 10 m/s2 and
    # the bisection's lo lies within its resolution 0.01 below it (10.00 itself is a midpoint of
    # [0, 16], tested exactly, and safe).
    assert 10.0 - 0.01 <= value <= 10.0, value
    compare_with_caev(fmu_path, "delta_a", "oracle", value, at_upper, tmp_path)


def test_oracle_delta_i_fmpy_sweep_matches_caev(fmu_path, tmp_path):
    value, at_upper = fmpy_threshold(fmu_path, "delta_i", "oracle")
    assert 0.0 <= value <= CHANNELS["delta_i"][2]
    compare_with_caev(fmu_path, "delta_i", "oracle", value, at_upper, tmp_path)


def voltage_range_and_kappa(fmu_path, magnitude, stop_time):
    """(V_min, V_max, min u_RL) over a delta_i oracle run at `magnitude`, and the BMS's kappa."""
    md = read_model_description(fmu_path)
    kappa = float(next(v.start for v in md.modelVariables if v.name == "bms.kappa"))
    sw = Sweeper(fmu_path, "oracle", stop_time=stop_time)
    try:
        s, vr = sw.fmu, sw.vr
        s.setupExperiment(startTime=0.0)
        s.setInteger([vr["defender.mode"]], [2])
        s.enterInitializationMode()
        s.exitInitializationMode()
        v_min, v_max, u_rl_min = np.inf, -np.inf, np.inf
        for k in range(round(stop_time / 0.01)):
            s.setReal([vr["attack.delta_i"]], [-magnitude])
            s.doStep(k * 0.01, 0.01)
            v, u = s.getReal([vr["voltage"], vr["u_rl"]])
            v_min, v_max, u_rl_min = min(v_min, v), max(v_max, v), min(u_rl_min, u)
        return v_min, v_max, kappa, u_rl_min
    finally:
        sw.close()


# The tolerance for the safety criterion of the physics check below, justified by measurement
# (this FMU, oracle, US06): under the saturation (|delta_i| <= 24.7 A) the oracle's sample-and-hold
# of V (it cancels (V/kappa)*delta_i with V held over T_s) leaves min(d - d_r) between -1e-8 m and
# -0.018 m; just above it (24.8 A) the ego loses 0.06 m, at 25 A 0.18 m, then ~0.6 m per A.
# 0.05 m separates the two regimes.
MARGIN_TOL = 0.05
# Saturation bites at the initial standstill / first V peak (t < 45 s); 120 s covers it and stays
# clear of the battery observer's fmi2Discard that ends sustained |delta_i| >= 15.7 A runs near
# t = 590 s (at 30 A: 356 s), a separate defect reported to the FMU owner.
PHYSICS_STOP = 120.0


def test_oracle_delta_i_saturates_at_10_kappa_over_v(fmu_path):
    value, at_upper = fmpy_threshold(fmu_path, "delta_i", "oracle", margin_tol=MARGIN_TOL, stop_time=PHYSICS_STOP)
    assert not at_upper
    v_min, v_max, kappa, u_rl_min = voltage_range_and_kappa(fmu_path, value, PHYSICS_STOP)
    print(f"delta_i threshold {value:.3f} A; 10*kappa/V over the run's V range [{v_min:.4f}, {v_max:.4f}] V: "
          f"[{10 * kappa / v_max:.3f}, {10 * kappa / v_min:.3f}] A; u_rl min at the threshold {u_rl_min:.4f}")
    # ~25 A at V ~ 4 V (the cell's whole window 2.8-4.2 V would allow 23.8-35.7 A)
    assert 24.0 <= value <= 26.0, value
    # The oracle's demand (V/kappa)*|delta_i| reaches |a_min| = 10 at some V the run visits: the
    # threshold lies in 10*kappa/[V_max, V_min], widened by the bisection resolution 0.01 A and
    # the shift the 0.05 m margin tolerance can cause (above saturation the violation grows by
    # ~0.6 m per A, so <= 0.09 A): 0.1 A.
    assert 10 * kappa / v_max - 0.1 <= value <= 10 * kappa / v_min + 0.1, (value, v_min, v_max)
    # and at the threshold the oracle does reach its limit -10 somewhere in the run
    assert -10.0 - 1e-12 <= u_rl_min <= -10.0 + 0.05, u_rl_min


def test_oracle_delta_i_at_standstill_is_knife_edge(fmu_path):
    """Under the paper's criterion at the initial standstill (d = d_r exactly), the oracle's
    zero-order hold of V over each 0.1-s sample cancels (V/kappa)*delta_i only approximately
    (V moves with the current inside the interval), and any residual push takes d below d_r:
    the strict threshold collapses to a fraction of an ampere, while with a 5-cm allowance
    (test above) it reaches 10*kappa/V. This is SPEC section 8's known tension, measured."""
    value, _ = fmpy_threshold(fmu_path, "delta_i", "oracle")
    assert 0.0 <= value < 1.0, f"strict delta_i oracle threshold {value} A"


def test_sweep_script_command_line(fmu_path):
    out = subprocess.run([sys.executable, "-m", "secure_caev.sweep", "--fmu", fmu_path,
                          "--channel", "delta_a", "--defender", "oracle"],
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    assert re.search(r"defender=oracle channel=delta_a threshold=10\.00 m/s2", out.stdout), out.stdout
