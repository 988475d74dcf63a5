"""The shared scenario set: every scenario file `caev simulate` accepts runs through the FMU by
`secure_caev.runs.run_scenario` with the same signals and metrics, and every file that
`caev simulate` refuses is refused by the package too, both naming the field.

The set is `harness/scenarios/*.toml` (the user-facing examples) and `tests/scenarios/*`
(nested tables such as `[battery.anode]`, the `[noise]` tables, JSON, every block); the refused
ones are `tests/scenarios/refused/*`, each with a `# refused: FIELD` first line.
"""

import dataclasses
import re
import subprocess

import numpy as np
import pandas as pd
import pytest

from conftest import ROOT
from secure_caev.model import Vocabulary
from secure_caev.runs import ScenarioError, integer_codes, load_scenario, run_scenario, scenario_settings

SHARED = sorted((ROOT / "harness" / "scenarios").glob("*.toml")) + sorted(
    p for p in (ROOT / "tests" / "scenarios").iterdir() if p.suffix in (".toml", ".json")
)
REFUSED = sorted((ROOT / "tests" / "scenarios" / "refused").glob("*.toml"))


def caev_simulate(path, out):
    """`caev simulate` on a file: (exit code, metrics printed {name: value}, stderr)."""
    r = subprocess.run(["cargo", "run", "--release", "-q", "-p", "caev-harness", "--", "simulate", str(path),
                        "--out", str(out)], cwd=ROOT, capture_output=True, text=True)
    metrics = {}
    for line in r.stdout.splitlines():
        m = re.match(r"^  (\S.*?)\s+(-?[\d.]+|inf|-inf|NaN)\s+\S+$", line)
        if m:
            metrics[m.group(1).strip()] = float(m.group(2))
    return r.returncode, metrics, r.stderr


def test_the_shared_set_covers_nested_tables_noise_and_json():
    names = set()
    for path in SHARED:
        sc = load_scenario(path)
        names |= {f"{k}.{j}" for k, v in sc.items() if isinstance(v, dict) for j, w in v.items() if isinstance(w, dict)}
        names |= {k for k in sc}
    assert {"battery.anode", "battery.cathode", "noise.gap", "noise.current"} <= names, names
    assert {"cacc", "vehicle", "battery", "bms", "leader", "residual", "defender", "solver", "noise"} <= names
    assert any(p.suffix == ".json" for p in SHARED)


@pytest.mark.parametrize("path", SHARED, ids=lambda p: p.name)
def test_scenario_runs_the_same_through_caev_simulate_and_the_package(path, fmu_path, tmp_path):
    """Same master, same model: every common signal is bitwise equal at every sample, and the
    metrics `caev simulate` prints that the FMU reports as outputs (the running min(d - d_r) and
    the collision flag, both over every internal step) are the FMU's final outputs."""
    code, metrics, stderr = caev_simulate(path, tmp_path / "caev.csv")
    assert code == 0, stderr
    ref = pd.read_csv(tmp_path / "caev.csv")
    res = run_scenario(fmu_path, path)
    assert len(res) == len(ref)
    common = [n for n in res.dtype.names if n in ref.columns]
    assert {"time", "d", "e", "voltage", "current", "cs_anode", "r_v", "min_margin"} <= set(common), common
    for n in common:
        np.testing.assert_array_equal(res[n], ref[n].to_numpy(), err_msg=f"{path.name}: {n}")
    # `caev simulate` prints them with 6 decimals.
    assert abs(metrics["min(d - d_r)"] - res["min_margin"][-1]) <= 5e-7, (metrics, res["min_margin"][-1])
    assert metrics["collision (d <= 0)"] == res["collision"][-1]


@pytest.mark.parametrize("path", REFUSED, ids=lambda p: p.name)
def test_a_scenario_caev_simulate_refuses_is_refused_by_the_package_naming_the_field(path, fmu_path, tmp_path):
    field = re.match(r"# refused: (\S+)", path.read_text()).group(1)
    code, _, stderr = caev_simulate(path, tmp_path / "caev.csv")
    assert code != 0 and field in stderr, stderr
    with pytest.raises(ScenarioError, match=re.escape(field)) as err:
        run_scenario(fmu_path, path)
    assert path.name in str(err.value)


def test_every_parameter_of_the_fmu_can_be_set_from_a_scenario(model_description):
    """A scenario naming every parameter at its start value, written as nested tables, is
    accepted and gives back exactly those start values (the blocks come from the FMU)."""
    vocab = Vocabulary(model_description)
    scenario = {}
    for name, var in vocab.parameters.items():
        *path, key = name.split(".")
        table = scenario
        for part in path:
            table = table.setdefault(part, {})
        table[key] = int(var.start) if var.is_integer else var.start
    start, *_ = scenario_settings(scenario, vocab, {})
    assert start == {n: (int(v.start) if v.is_integer else v.start) for n, v in vocab.parameters.items()}
    assert vocab.blocks == tuple(dict.fromkeys(n.split(".")[0] for n in vocab.parameters))
    assert "noise" in vocab.blocks and vocab.attack_channels[:2] == ("delta_a", "delta_i")


def test_caev_simulate_accepts_every_numeric_parameter_the_fmu_declares(fmu_path, model_description, tmp_path):
    """A JSON scenario generated from the model description, every parameter that is a plain
    number (not a coded mode or switch) at its start value in nested tables, runs through
    `caev simulate` and the package alike: the FMU's parameter names are the CLI's scenario keys."""
    import json

    vocab = Vocabulary(model_description)
    coded = integer_codes(fmu_path)
    scenario = {"name": "every-parameter", "stop_time": 2.0, "output_interval": 0.01}
    written = []
    for name, var in vocab.parameters.items():
        if name in coded or var.type == "Boolean":
            continue
        *path, key = name.split(".")
        table = scenario
        for part in path:
            table = table.setdefault(part, {})
        table[key] = int(var.start) if var.is_integer else var.start
        written.append(name)
    assert len(written) > 50 and {"battery.anode.radius", "noise.seed", "noise.gap.sigma"} <= set(written)
    path = tmp_path / "every-parameter.json"
    path.write_text(json.dumps(scenario, indent=1))
    code, metrics, stderr = caev_simulate(path, tmp_path / "caev.csv")
    assert code == 0, stderr
    ref = pd.read_csv(tmp_path / "caev.csv")
    res = run_scenario(fmu_path, path)
    for n in [n for n in res.dtype.names if n in ref.columns]:
        np.testing.assert_array_equal(res[n], ref[n].to_numpy(), err_msg=n)


def test_declared_input_ranges_are_enforced(model_description):
    """An attack outside an input's declared range is refused before the run, naming the input,
    the time and the range (the bound is the model description's, here narrowed on purpose)."""
    vocab = Vocabulary(model_description)
    var = vocab.attack_input("delta_i")
    vocab.inputs[var.name] = dataclasses.replace(var, min=-5.0, max=5.0)
    from secure_caev.runs import _input_samples

    attack = {"delta_a": [], "delta_i": [{"kind": "ramp", "slope": -1.0, "onset": 1.0}]}
    with pytest.raises(ScenarioError, match=r"`attack.delta_i` = -5.01 at t = 6.01 s is outside .*\[-5, 5\]"):
        _input_samples(attack, vocab, 0.01, 1000, "s.toml")
    assert len(_input_samples(attack, vocab, 0.01, 600, "s.toml")["delta_i"]) == 600
