"""Shared fixtures: the packed FMU and the model core's in-process Case-1 reference.

The FMU is built once per session with `cargo run --release -p caev-harness -- pack`
unless the environment variable CAEV_FMU names an existing .fmu.

Tests marked `slow` (minutes: the Stable-Baselines3 training run) are skipped unless pytest is
given `--run-slow`.
"""

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
DATA = Path(__file__).resolve().parent / "data"


def pytest_addoption(parser):
    parser.addoption("--run-slow", action="store_true", help="also run the tests marked slow (minutes each)")


def pytest_configure(config):
    config.addinivalue_line("markers", "slow: minutes long; skipped unless pytest is given --run-slow")


def pytest_collection_modifyitems(config, items):
    if config.getoption("--run-slow"):
        return
    skip = pytest.mark.skip(reason="slow: run with --run-slow")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)


def cargo_run(*args, **kw):
    return subprocess.run(
        ["cargo", "run", "--release", "-q", "-p", "caev-harness", "--", *args],
        cwd=ROOT,
        check=True,
        **kw,
    )


@pytest.fixture(scope="session")
def fmu_path():
    env = os.environ.get("CAEV_FMU")
    if env:
        p = Path(env)
        assert p.is_file(), f"CAEV_FMU={env} does not exist"
        return str(p)
    out = ROOT / "dist" / "SecureCaev.fmu"
    cargo_run("pack", "--out", str(out))
    return str(out)


@pytest.fixture(scope="session")
def model_description(fmu_path):
    from fmpy import read_model_description

    return read_model_description(fmu_path)


@pytest.fixture(scope="session")
def vrs(model_description):
    return {v.name: v.valueReference for v in model_description.modelVariables}


@pytest.fixture(scope="session")
def case1_reference(tmp_path_factory):
    """The core's own run of Case 1 (`caev simulate`), as a structured array."""
    out = tmp_path_factory.mktemp("ref") / "case1.csv"
    cargo_run("simulate", str(DATA / "case1.toml"), "--out", str(out), stdout=subprocess.DEVNULL)
    return np.genfromtxt(out, delimiter=",", names=True, deletechars="", dtype=float)


def case1_input():
    return np.array(
        [(0.0, 10.0, -2.0), (600.0, 10.0, -2.0)],
        dtype=[("time", float), ("attack.delta_a", float), ("attack.delta_i", float)],
    )
