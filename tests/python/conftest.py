"""Shared fixtures: the packed FMUs (FMI 2.0 and FMI 3.0), the model core's in-process Case-1
reference, and the golden cases run once per session and FMU.

The FMUs are built once per session with `cargo run --release -p caev-harness -- pack` (which
writes both archives) unless the environment variable CAEV_FMU names an existing .fmu; the
FMI 3.0 archive is then CAEV_FMU3, or `<name>-fmi3.fmu` beside CAEV_FMU.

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
def fmu3_path(fmu_path):
    """The FMI 3.0 archive `caev pack` writes beside the FMI 2.0 one."""
    p = Path(os.environ.get("CAEV_FMU3") or Path(fmu_path).with_name(Path(fmu_path).stem + "-fmi3.fmu"))
    assert p.is_file(), f"{p} does not exist (caev pack writes it beside {fmu_path})"
    return str(p)


_GOLDEN_RUNS = {}


def golden_run(fmu, folder):
    """One golden case through `fmu` by FMPy (secure_caev.runs.run_golden_case), once per session:
    (reference, result at the reference times, opt, wall seconds)."""
    import time

    from secure_caev.runs import run_golden_case

    key = (str(fmu), str(folder))
    if key not in _GOLDEN_RUNS:
        t0 = time.perf_counter()
        ref, res, opt = run_golden_case(fmu, folder)
        _GOLDEN_RUNS[key] = (ref, res, opt, time.perf_counter() - t0)
    return _GOLDEN_RUNS[key]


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
