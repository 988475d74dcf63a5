"""The platoon SSP package written by `caev platoon` runs unchanged in libcosim and Ecos and
gives the master's results to 1e-9; FMPy's `simulate_ssp` runs it once the inline parameter
bindings (which it reads but does not apply) are handed to it as a parameter set.

Every tool steps the system the same way (Jacobi: all instances step, then the outputs are
copied along the connections), so the comparison is value for value at the same step count.
"""

import numpy as np
import pytest

from conftest import cargo_run

N = 4
STOP = 60.0
H = 0.01
SIGNALS = ["d", "w", "a", "e", "min_margin"]


@pytest.fixture(scope="module")
def platoon(tmp_path_factory, fmu_path):
    """A platoon of 4, Case 1 on follower 1, baseline defenders, every step written."""
    out = tmp_path_factory.mktemp("platoon")
    cargo_run(
        "platoon", "--fmu", fmu_path, "-n", str(N), "--stop-time", str(STOP), "--step", str(H),
        "--attack", "1=10,-2", "--defender", "baseline", "--defender", "3=oracle",
        "--every", "1", "--out", str(out),
    )
    rows = {
        i: np.genfromtxt(out / f"follower{i}.csv", delimiter=",", names=True, deletechars="", dtype=float)
        for i in range(1, N + 1)
    }
    return out / "platoon.ssp", rows


def at_step(rows, k):
    assert abs(rows["time"][k] - k * H) < 1e-9
    return rows[k]


def test_the_master_run_is_a_platoon(platoon):
    """Follower i+1 receives follower i's w and a of the previous communication point t_k and
    extrapolates w_c(t) = w + a·(t − t_k) over the step (leader.profile = 4)."""
    _, rows = platoon
    for i in range(2, N + 1):
        prev = rows[i - 1]
        np.testing.assert_allclose(rows[i]["w_c"][1:], prev["w"][:-1] + H * prev["a"][:-1], rtol=1e-12, atol=1e-12)
    # The attack hits follower 1 only: its error is far larger than the others'.
    assert np.max(np.abs(rows[1]["e"])) > 10 * np.max(np.abs(rows[2]["e"]))


def test_libcosim_runs_the_package_like_the_master(platoon, vrs):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    ssp, rows = platoon
    # The step comes from the package's osp:FixedStepAlgorithm annotation.
    ex = CosimExecution.from_ssp_file(ssp_path=str(ssp), step_size=None)
    idx = {s.name.decode(): s.index for s in ex.slave_infos()}
    assert sorted(idx) == [f"follower{i}" for i in range(1, N + 1)]
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    checked = 0
    for k in range(100, int(STOP / H) + 1, 100):
        assert ex.simulate_until(target_time=k * int(H * 1e9))
        for i in range(1, N + 1):
            got = obs.last_real_values(idx[f"follower{i}"], [vrs[n] for n in SIGNALS])
            ref = at_step(rows[i], k)
            for n, v in zip(SIGNALS, got):
                np.testing.assert_allclose(v, ref[n], rtol=1e-9, atol=1e-12, err_msg=f"follower{i}.{n} at step {k}")
                checked += 1
    assert checked == len(SIGNALS) * N * 60


def test_ecos_runs_the_package_like_the_master(platoon):
    from ecospy import EcosSimulation

    ssp, rows = platoon
    with EcosSimulation(step_size=H, ssp_path=str(ssp)) as sim:
        # Ecos applies the inline parameter sets of the name it is given; the package names them all "platoon".
        sim.init(parameter_set="platoon")
        for k in range(500, int(STOP / H) + 1, 500):
            sim.step(500)
            for i in range(1, N + 1):
                ref = at_step(rows[i], k)
                for n in SIGNALS:
                    np.testing.assert_allclose(sim.get_real(f"follower{i}::{n}"), ref[n], rtol=1e-9, atol=1e-12,
                                               err_msg=f"follower{i}.{n} at step {k}")
        sim.terminate()


def test_fmpy_runs_the_package_with_its_bindings_refed(platoon):
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssd

    ssp, rows = platoon
    ssd = read_ssd(str(ssp))
    params = []
    for c in ssd.system.elements:
        for b in c.parameterBindings:
            for ps in b.parameterValues:
                params += [Parameter(name=f"{c.name}.{p.name}", type=p.type, value=p.value) for p in ps.parameters]
    assert len(params) == 2 * N + 2  # leader.profile and defender.mode each, the attack on follower 1
    res = simulate_ssp(str(ssp), stop_time=STOP, step_size=H, parameter_set=ParameterSet(parameters=params))
    # FMPy labels each row with the step's start time; its values are those after the step.
    n = min(len(res), int(STOP / H))
    for i in range(1, N + 1):
        for name in ["w", "a"]:
            np.testing.assert_allclose(res[f"follower{i}.{name}"][:n], rows[i][name][1 : n + 1], rtol=1e-9,
                                       atol=1e-12, err_msg=f"follower{i}.{name}")
