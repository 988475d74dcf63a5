"""The `secure_caev` package (harness/python): its vocabulary read from the model description,
the scenario runner's checks and the CSV files the harness writes read by pandas and FMPy. The
scenario runner against `caev simulate`: test_scenarios.py; the installed package and the
README's "From Python" example: test_install.py."""

import dataclasses
import re
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from fmpy.util import read_csv

from conftest import ROOT, cargo_run
from secure_caev.model import Vocabulary
from secure_caev.runs import ScenarioError, attack_value, integer_codes, load_scenario, run_scenario

SCENARIOS = ROOT / "harness" / "scenarios"


def test_codes_come_from_the_fmu(fmu_path):
    codes = integer_codes(fmu_path)
    assert codes["defender.mode"] == ["off", "baseline", "oracle", "ppo", "external", "ppo_paper"]
    assert codes["leader.profile"][:3] == ["us06", "udds", "hwfet"]
    assert codes["bms.mode"] == ["ideal", "literal"]


def test_the_vocabulary_is_the_model_descriptions(fmu_path, model_description):
    """Blocks, attack channels and ranges come from modelDescription.xml: every parameter's
    block is a block, every `attack.*` input a channel, and the declared bounds are read."""
    vocab = Vocabulary.of(fmu_path)
    params = [v for v in model_description.modelVariables if v.causality == "parameter"]
    assert list(vocab.parameters) == [v.name for v in params]
    assert set(vocab.blocks) == {v.name.split(".")[0] for v in params}
    assert {"cacc", "battery", "noise", "solver"} <= set(vocab.blocks)
    inputs = [v.name for v in model_description.modelVariables if v.causality == "input"]
    assert ["attack." + c for c in vocab.attack_channels] == [n for n in inputs if n.startswith("attack.")]
    assert vocab.parameters_under("battery")[:2] == ["anode", "cathode"]
    mode = vocab.parameters["defender.mode"]
    assert (mode.min, mode.max) == (0, len(integer_codes(fmu_path)["defender.mode"]) - 1)
    assert vocab.parameters["cacc.h"].min == 0 and vocab.parameters["cacc.h"].max == float("inf")


def test_the_sweep_takes_its_defenders_from_the_fmu_and_keeps_to_the_declared_range(fmu_path):
    from secure_caev import sweep

    with pytest.raises(ValueError, match=r"defender.mode has no code 'clairvoyant'.*ppo_paper"):
        sweep.Sweeper(fmu_path, "clairvoyant")
    with pytest.raises(SystemExit):
        sweep.main(["--fmu", fmu_path, "--defender", "clairvoyant"])
    vocab = Vocabulary.of(fmu_path)
    var = vocab.inputs["attack.delta_i"]
    vocab.inputs[var.name] = dataclasses.replace(var, min=-30.0)
    with pytest.raises(ValueError, match=r"delta_i = -50 is outside the declared range \[-30, inf\]"):
        sweep.check_magnitude(vocab, "delta_i", 50.0)
    sweep.check_magnitude(vocab, "delta_i", 30.0)
    assert sweep.declared_upper(vocab, "delta_i") == 30.0 and sweep.declared_upper(vocab, "delta_a") == float("inf")


def test_the_environment_refuses_attack_ranges_outside_the_declared_ones(fmu_path, monkeypatch):
    pytest.importorskip("gymnasium")
    from secure_caev import gym_env, vector_env

    class Narrow(Vocabulary):
        def __init__(self, md):
            super().__init__(md)
            v = self.inputs["attack.delta_a"]
            self.inputs[v.name] = dataclasses.replace(v, min=-5.0, max=5.0)

    monkeypatch.setattr(gym_env, "Vocabulary", Narrow)
    monkeypatch.setattr(vector_env, "Vocabulary", Narrow)
    message = (r"episodes.delta_a_max = 10: the attack range \[-10, 10\] of attack.delta_a is outside the FMU's "
               r"declared range \[-5, 5\]")
    with pytest.raises(ValueError, match=message):
        gym_env.SecureCaevEnv(fmu=fmu_path)
    with pytest.raises(ValueError, match=message):
        vector_env.SecureCaevVecEnv(2, fmu=fmu_path)
    for env in (gym_env.SecureCaevEnv(fmu=fmu_path, episodes={"delta_a_max": 5.0}),
                vector_env.SecureCaevVecEnv(2, fmu=fmu_path, episodes={"delta_a_max": 5.0})):
        env.close()


def test_attack_profiles_add_up():
    a = load_scenario(SCENARIOS / "highway-ramp-sine.toml")["attack"]
    # ramp 0.2 /s from 30 s, capped at 12, ends at 200 s
    assert attack_value(a["delta_a"], 29.99) == 0.0
    assert attack_value(a["delta_a"], 40.0) == pytest.approx(2.0, abs=1e-12)
    assert attack_value(a["delta_a"], 150.0) == 12.0 and attack_value(a["delta_a"], 200.0) == 0.0
    # sine 10 A at 0.05 Hz from 60 s, plus a -15 A pulse of 5 s every 20 s on [150, 250)
    assert attack_value(a["delta_i"], 65.0) == pytest.approx(10.0, abs=1e-12)
    assert attack_value(a["delta_i"], 152.0) == pytest.approx(10.0 * np.sin(2 * np.pi * 0.05 * 92.0) - 15.0)


def test_scenario_errors_name_the_field(fmu_path, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[defender]\nmode = "clairvoyant"\n')
    with pytest.raises(ScenarioError, match=r"bad.toml: `defender.mode` = 'clairvoyant'.*off, baseline, oracle"):
        run_scenario(fmu_path, bad)
    bad.write_text("[cacc]\nhh = 1.0\n")
    with pytest.raises(ScenarioError, match=r"`cacc.hh` is not a parameter"):
        run_scenario(fmu_path, bad)
    bad.write_text('[[attack.delta_a]]\nkind = "step"\n')
    with pytest.raises(ScenarioError, match=r"attack.delta_a\[0\] \(step\): missing \['magnitude'\]"):
        run_scenario(fmu_path, bad)


PLAIN_NUMBER = re.compile(r"^-?\d+(\.\d+)?$")


def check_plain_csv(path, columns):
    text = Path(path).read_text().splitlines()
    assert text[0] == ",".join(columns), text[0]
    for line in text[1:50] + text[-50:]:
        assert all(PLAIN_NUMBER.match(x) for x in line.split(",")), line
    frame = pd.read_csv(path)
    # Every column numeric (a column of whole numbers, e.g. a constant current 1, reads as int).
    assert list(frame.columns) == columns and all(np.issubdtype(t, np.number) for t in frame.dtypes)
    table = read_csv(str(path))
    assert list(table.dtype.names) == columns and len(table) == len(frame)
    for c in columns:
        np.testing.assert_array_equal(table[c], frame[c].to_numpy(dtype=float))
    return frame


def test_pandas_and_fmpy_read_caev_battery(tmp_path):
    """`caev battery` with a current step given as a repeated time stamp: plain decimals, the
    time on the grid, and the current before/after the step."""
    prof = tmp_path / "step.csv"
    prof.write_text("time,current\n0,1\n10,1\n10,3\n20,3\n")
    out = tmp_path / "cell.csv"
    cargo_run("battery", "--current", str(prof), "--dt", "0.1", "--every", "1", "--out", str(out), stdout=subprocess.DEVNULL)
    f = check_plain_csv(out, ["time", "current", "voltage", "cs_anode", "cs_cathode", "soc"])
    np.testing.assert_array_equal(f["time"].to_numpy(), np.arange(len(f)) * 0.1)
    assert f["time"].iloc[-1] == 20.0
    assert set(f.loc[f["time"] < 10.0, "current"]) == {1.0}
    assert set(f.loc[f["time"] > 10.0, "current"]) == {3.0}


def test_pandas_and_fmpy_read_caev_simulate(tmp_path):
    out = tmp_path / "sim.csv"
    cargo_run("simulate", str(ROOT / "tests/python/data/case1.toml"), "--out", str(out), stdout=subprocess.DEVNULL)
    header = out.read_text().splitlines()[0].split(",")
    f = check_plain_csv(out, header)
    np.testing.assert_array_equal(f["time"].to_numpy(), np.arange(len(f)) * 0.01)
