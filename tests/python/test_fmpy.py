"""FMPy: validation, Case 1 against the core, and FMU2Slave by hand."""

import ctypes
import subprocess
import sys
import time
import zipfile

import numpy as np
import pytest
from fmpy import extract, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from conftest import case1_input

EXPORTED = [
    "fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2SetDebugLogging", "fmi2Instantiate",
    "fmi2FreeInstance", "fmi2SetupExperiment", "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset", "fmi2GetReal",
    "fmi2GetInteger", "fmi2GetBoolean", "fmi2GetString", "fmi2SetReal", "fmi2SetInteger",
    "fmi2SetBoolean", "fmi2SetString", "fmi2GetFMUstate", "fmi2SetFMUstate",
    "fmi2FreeFMUstate", "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate", "fmi2GetDirectionalDerivative", "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives", "fmi2DoStep", "fmi2CancelStep", "fmi2GetStatus",
    "fmi2GetRealStatus", "fmi2GetIntegerStatus", "fmi2GetBooleanStatus", "fmi2GetStringStatus",
]


def test_fmpy_validate_finds_no_problems(fmu_path):
    problems = validate_fmu(fmu_path)
    assert problems == []
    out = subprocess.run([sys.executable, "-m", "fmpy.cli", "validate", fmu_path], capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "No problems found" in out.stdout


def test_archive_layout_and_exported_symbols(fmu_path, tmp_path):
    with zipfile.ZipFile(fmu_path) as z:
        names = set(z.namelist())
        assert {"modelDescription.xml", "binaries/linux64/SecureCaev.so",
                "documentation/index.html"} <= names
        html = z.read("documentation/index.html").decode()
        assert "attack.delta_a" in html and "cs_anode" in html
        z.extract("binaries/linux64/SecureCaev.so", tmp_path)
    so = tmp_path / "binaries/linux64/SecureCaev.so"
    nm = subprocess.run(["nm", "-D", "--defined-only", str(so)], capture_output=True, text=True, check=True)
    syms = sorted(line.split()[2] for line in nm.stdout.splitlines())
    # The one binary serves both archives: the 34 fmi2 functions and the fmi3 ones (test_fmi3.py).
    assert [s for s in syms if not s.startswith("fmi3")] == sorted(EXPORTED)


def test_case1_equals_the_core_to_1e9(fmu_path, case1_reference):
    t0 = time.perf_counter()
    res = simulate_fmu(fmu_path, fmi_type="CoSimulation", start_time=0.0, stop_time=600.0,
                       output_interval=0.01, input=case1_input())
    wall = time.perf_counter() - t0
    ref = case1_reference
    assert len(res) == len(ref) == 60001
    np.testing.assert_array_equal(res["time"], ref["time"])
    names = [n for n in ref.dtype.names if n != "time"]
    assert set(names) <= set(res.dtype.names)
    worst = 0.0
    for n in names:
        a, b = res[n], ref[n]
        # The same measure as assert_allclose: <= 1 passes.
        worst = max(worst, float(np.max(np.abs(a - b) / (1e-12 + 1e-9 * np.abs(b)))))
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12, err_msg=n)
    # Case 1 without defender: the ego enters the unsafe region (SPEC §8 claim 1).
    assert res["min_margin"][-1] < 0
    print(f"simulate_fmu Case 1: {wall:.2f} s wall; max |fmu - ref| / (1e-12 + 1e-9 |ref|) = {worst:.3g}")


def test_variable_step_and_accumulated_time_in_fmpy(fmu_path):
    res = simulate_fmu(fmu_path, fmi_type="CoSimulation", stop_time=20.0, output_interval=0.013)
    assert abs(res["time"][-1] - 20.0) < 0.02
    assert np.all(np.isfinite(res["d"]))


def test_parameters_and_errors_through_fmpy(fmu_path):
    res = simulate_fmu(fmu_path, fmi_type="CoSimulation", stop_time=30.0, output_interval=0.01,
                       input=case1_input(), start_values={"defender.mode": 2, "defender.a_min": -12.0})
    assert np.all(res["u_rl"][res["time"] > 1] <= -10.0 + 1e-12)
    with pytest.raises(Exception):
        simulate_fmu(fmu_path, fmi_type="CoSimulation", stop_time=1.0, start_values={"cacc.h": -1.0})


@pytest.fixture
def slave(fmu_path, model_description, tmp_path):
    messages = []
    unzip = extract(fmu_path, str(tmp_path / "x"))
    s = FMU2Slave(guid=model_description.guid, unzipDirectory=unzip,
                  modelIdentifier=model_description.coSimulation.modelIdentifier,
                  instanceName="slave")
    s.instantiate(loggingOn=False, callbacks=None)
    yield s
    s.freeInstance()


def run(s, vrs, t0, t1, h=0.01):
    n0, n1 = round(t0 / h), round(t1 / h)
    for n in range(n0, n1):
        s.setReal([vrs["attack.delta_a"], vrs["attack.delta_i"]], [10.0, -2.0])
        s.doStep(n * h, h)


def test_fmu2slave_state_serialize_reset_and_logging(slave, vrs, model_description):
    s = slave
    outs = [v.valueReference for v in model_description.modelVariables if v.causality == "output"]
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    run(s, vrs, 0.0, 5.0)
    state = s.getFMUstate()
    blob = s.serializeFMUstate(state)
    assert bytes(blob[:8]) == b"SCAEVST\0"
    run(s, vrs, 5.0, 10.0)
    first = s.getReal(outs)
    s.setFMUstate(state)
    run(s, vrs, 5.0, 10.0)
    assert s.getReal(outs) == first, "restore and step again is bit-identical"
    s.freeFMUstate(state)
    state2 = s.deSerializeFMUstate(blob)
    s.setFMUstate(state2)
    run(s, vrs, 5.0, 10.0)
    assert s.getReal(outs) == first, "deserialize and step again is bit-identical"
    s.freeFMUstate(state2)
    # A corrupted blob is refused with fmi2Error, not a crash.
    bad = bytearray(blob)
    bad[100] ^= 0xFF
    with pytest.raises(Exception):
        s.deSerializeFMUstate(bytes(bad))
    # Reset, then a fresh run reproduces the first one.
    s.reset()
    s.setDebugLogging(True, ["logEvents", "logStatusError"])
    s.setDebugLogging(False, [])
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    run(s, vrs, 0.0, 10.0)
    assert s.getReal(outs) == first
    assert s.getRealStatus(2) == pytest.approx(10.0, abs=1e-12)
    s.terminate()


def test_fmu2slave_logging_honours_logging_on_and_set_debug_logging(fmu_path, model_description, tmp_path):
    from fmpy.fmi2 import defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

    seen = []

    def logger(component, instanceName, status, category, message):
        seen.append((status, category.decode(), message.decode().replace("%%", "%")))

    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(logger)
    cb.allocateMemory = defaultCallbacks.allocateMemory
    cb.freeMemory = defaultCallbacks.freeMemory
    unzip = extract(fmu_path, str(tmp_path / "y"))
    s = FMU2Slave(guid=model_description.guid, unzipDirectory=unzip,
                  modelIdentifier="SecureCaev", instanceName="log")
    s.instantiate(loggingOn=False, callbacks=cb)
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    assert not [m for m in seen if m[1] == "logEvents"], seen
    s.setDebugLogging(True, ["logEvents"])
    state = s.getFMUstate()
    s.freeFMUstate(state)
    assert any(c == "logEvents" and "fmi2GetFMUstate" in m for _, c, m in seen), seen
    with pytest.raises(Exception):
        s.doStep(1.0, 0.01)  # wrong communication point
    status, category, message = seen[-1]
    assert (status, category) == (3, "logStatusError")
    assert "currentCommunicationPoint = 1 s does not match" in message
    s.freeInstance()
