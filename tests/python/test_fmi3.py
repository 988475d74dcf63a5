"""The FMI 3.0 archive (SecureCaev-fmi3.fmu) through importers nobody here wrote: FMPy (validate,
simulate_fmu, FMU3Slave by hand), fmusim of the Reference FMUs and, for the typed FMI 2.0 archive,
the FMU Compliance Checker. Every golden case through FMI 3.0 gives the FMI 2.0 results bit for bit.

fmusim and the Compliance Checker are built from their sources outside the repository (README,
"FMI 3.0"); the tests that need them skip with the reason when they are absent (FMUSIM and
FMU_CHECK name the executables, else they are looked up on PATH).
"""

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi3 import FMU3Slave, _FMU3
from fmpy.util import read_csv
from fmpy.validation import validate_fmu

from conftest import case1_input, golden_run
from secure_caev.runs import golden_cases, integer_codes

GOLDEN = Path(__file__).resolve().parents[1] / "golden"
CASES = [p.name for p in golden_cases(GOLDEN)]
# Every function of the FMI 3.0 API, as FMPy (an independent reading of fmi3Functions.h) knows them.
FMI3_FUNCTIONS = sorted(n for n in dir(_FMU3) if n.startswith("fmi3"))


def test_fmpy_validate_finds_no_problems_in_the_fmi3_archive(fmu3_path):
    assert validate_fmu(fmu3_path) == []
    out = subprocess.run([sys.executable, "-m", "fmpy.cli", "validate", fmu3_path], capture_output=True, text=True)
    assert out.returncode == 0 and "No problems found" in out.stdout, out.stdout + out.stderr


def test_archive_layout_and_the_binary_exports_every_fmi3_function(fmu3_path, tmp_path):
    with zipfile.ZipFile(fmu3_path) as z:
        names = set(z.namelist())
        assert {"modelDescription.xml", "binaries/x86_64-linux/SecureCaev.so", "documentation/index.html"} <= names
        assert not any(n.startswith(("binaries/linux64", "binaries/win64", "binaries/darwin64")) for n in names)
        z.extract("binaries/x86_64-linux/SecureCaev.so", tmp_path)
    nm = subprocess.run(["nm", "-D", "--defined-only", str(tmp_path / "binaries/x86_64-linux/SecureCaev.so")],
                        capture_output=True, text=True, check=True)
    syms = sorted(line.split()[2] for line in nm.stdout.splitlines())
    assert len(FMI3_FUNCTIONS) == 75
    assert [s for s in syms if s.startswith("fmi3")] == FMI3_FUNCTIONS


def test_the_fmi3_model_description_types_every_mode_and_switch(fmu_path, fmu3_path):
    md3, md2 = read_model_description(fmu3_path), read_model_description(fmu_path)
    assert md3.fmiVersion == "3.0" and md2.fmiVersion == "2.0"
    assert md3.instantiationToken == md2.guid, "one identity for both archives"
    cs = md3.coSimulation
    assert cs.modelIdentifier == "SecureCaev"
    # FMPy keeps FMI 2.0's spelling of the FMU-state flags for both versions.
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate and cs.canHandleVariableCommunicationStepSize
    assert not cs.hasEventMode and not cs.providesIntermediateUpdate and not cs.mightReturnEarlyFromDoStep
    assert not cs.providesDirectionalDerivative and not cs.providesAdjointDerivatives
    v3 = {v.name: v for v in md3.modelVariables}
    v2 = {v.name: v for v in md2.modelVariables}
    assert v3["time"].causality == "independent" and "time" not in v2
    assert set(v3) - {"time"} == set(v2)
    for name in v2:
        assert v3[name].valueReference == v2[name].valueReference, name
    # Modes: FMI 3.0 Enumeration of the core's types; FMI 2.0 Integer (libcosim and Ecos ignore
    # FMI 2.0 Enumeration variables). Switches: Boolean in both.
    mode = v3["defender.mode"]
    assert mode.type == "Enumeration" and mode.declaredType.name == "DefenderMode"
    assert [(i.name, int(i.value)) for i in mode.declaredType.items] == [
        ("off", 0), ("baseline", 1), ("oracle", 2), ("ppo", 3), ("external", 4), ("ppo_paper", 5)]
    assert v2["defender.mode"].type == "Integer"
    for name in ["vehicle.brake_hold", "bms.current_limit"]:
        assert v3[name].type == v2[name].type == "Boolean", name
    assert v3["battery.shells"].type == "Int32" and v3["cacc.h"].type == "Float64"
    # Display units.
    assert v3["w"].unit == "m/s" and v3["w"].displayUnit == "km/h"
    units = {u.name: u for u in md3.unitDefinitions}
    assert {d.name: d.factor for d in units["m/s"].displayUnits} == {"km/h": 3.6}
    # The package reads the same codes from either archive's modelDescription.xml.
    assert integer_codes(fmu3_path) == integer_codes(fmu_path)
    assert integer_codes(fmu_path)["leader.profile"] == ["us06", "udds", "hwfet", "constant", "external"]


def test_case1_through_fmi3_is_bitwise_the_fmi2_run(fmu_path, fmu3_path, case1_reference):
    kw = dict(fmi_type="CoSimulation", stop_time=600.0, output_interval=0.01, input=case1_input())
    r2, r3 = simulate_fmu(fmu_path, **kw), simulate_fmu(fmu3_path, **kw)
    assert r2.dtype.names == r3.dtype.names and len(r3) == 60001
    for n in r2.dtype.names:
        assert np.array_equal(r2[n].view(np.uint64), r3[n].view(np.uint64)), n
    np.testing.assert_allclose(r3["d"], case1_reference["d"], rtol=1e-9, atol=1e-12)
    assert r3["min_margin"][-1] < 0, "Case 1 without defender enters d < d_r"


@pytest.mark.parametrize("case", CASES)
def test_every_golden_case_through_fmi3_gives_the_fmi2_results_bitwise(case, fmu_path, fmu3_path):
    ref, r2, _, _ = golden_run(fmu_path, GOLDEN / case)
    _, r3, _, wall = golden_run(fmu3_path, GOLDEN / case)
    assert r2.dtype.names == r3.dtype.names and len(r3) == len(ref)
    differ = [n for n in r2.dtype.names if not np.array_equal(r2[n].view(np.uint64), r3[n].view(np.uint64))]
    assert not differ, f"{case}: FMI 3.0 differs from FMI 2.0 in {differ}"
    print(f"{case}: FMI 3.0 = FMI 2.0 bit for bit ({len(r2.dtype.names)} columns, simulate_fmu {wall:.1f} s)")


@pytest.fixture
def slave3(fmu3_path, tmp_path):
    md = read_model_description(fmu3_path)
    unzip = extract(fmu3_path, str(tmp_path / "x"))
    seen = []

    def log(env, status, category, message):
        seen.append((status, category.decode(), message.decode()))

    s = FMU3Slave(guid=md.instantiationToken, unzipDirectory=unzip,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="slave3")
    s.instantiate(loggingOn=True, logMessage=log)
    s.setDebugLogging(False, ["logAll", "logEvents"])
    s.md, s.seen = md, seen
    yield s
    s.freeInstance()


def steps(s, vr, t0, t1, h=0.01):
    for n in range(round(t0 / h), round(t1 / h)):
        s.setFloat64([vr["attack.delta_a"], vr["attack.delta_i"]], [10.0, -2.0])
        event, terminate, early, last = s.doStep(n * h, h)
        assert (event, terminate, early) == (False, False, False) and last == pytest.approx((n + 1) * h, abs=1e-12)


def test_fmu3slave_state_serialize_reset_enumerations_and_the_end_of_a_run(slave3):
    s = slave3
    vr = {v.name: v.valueReference for v in s.md.modelVariables}
    outs = [v.valueReference for v in s.md.modelVariables if v.causality == "output"]
    s.setInt64([vr["defender.mode"]], [1])
    s.enterInitializationMode(startTime=0.0)
    s.exitInitializationMode()
    assert s.getInt64([vr["defender.mode"]]) == [1] and s.getBoolean([vr["bms.current_limit"]]) == [True]
    steps(s, vr, 0.0, 5.0)
    state = s.getFMUState()
    blob = s.serializeFMUState(state)
    assert blob[:8] == b"SCAEVST\0"
    steps(s, vr, 5.0, 10.0)
    first = s.getFloat64(outs)
    s.setFMUState(state)
    steps(s, vr, 5.0, 10.0)
    assert s.getFloat64(outs) == first, "restore and step again is bit-identical"
    s.freeFMUState(state)
    state2 = s.deserializeFMUState(blob)
    s.setFMUState(state2)
    steps(s, vr, 5.0, 10.0)
    assert s.getFloat64(outs) == first, "deserialize and step again is bit-identical"
    s.freeFMUState(state2)
    bad = bytearray(blob)
    bad[100] ^= 0xFF
    with pytest.raises(Exception):
        s.deserializeFMUState(bytes(bad))
    assert any(c == "logStatusError" and "checksum" in m for _, c, m in s.seen), s.seen[-3:]
    # Reset, then a run the model cannot finish ends with terminateSimulation.
    s.reset()
    s.setBoolean([vr["bms.current_limit"]], [False])
    s.enterInitializationMode(startTime=0.0)
    s.exitInitializationMode()
    s.setFloat64([vr["attack.delta_a"]], [1e5])
    event, terminate, early, last = s.doStep(0.0, 0.01)
    assert terminate and not early and 0.0 <= last < 0.01
    assert s.seen[-1][:2] == (1, "logStatusWarning") and "no real solution" in s.seen[-1][2], s.seen[-1]
    s.terminate()


def test_the_link_attack_inputs_act_through_fmpy_fmi3(slave3):
    """Delta_w and the jamming probability, set through FMPy's fmi3SetFloat64: the received speed is
    the leader's plus Delta_w exactly; with every packet lost it stays put while the leader moves;
    a jamming probability outside [0, 1] is refused with the range in the log."""
    s = slave3
    vr = {v.name: v.valueReference for v in s.md.modelVariables}
    declared = {v.name: v for v in s.md.modelVariables}
    assert declared["attack.loss"].causality == "input" and float(declared["attack.loss"].max) == 1.0
    s.enterInitializationMode(startTime=0.0)
    s.setFloat64([vr["attack.delta_w"]], [2.0])
    s.exitInitializationMode()
    h = 0.01
    w, rx, lost = vr["w_c"], vr["w_c_rx"], vr["link_lost"]
    for n in range(1000):
        s.doStep(n * h, h)
        w_c, w_c_rx, link_lost = s.getFloat64([w, rx, lost])
        assert abs(w_c_rx - w_c - 2.0) < 1e-12 and link_lost == 0.0, (n, w_c, w_c_rx)
    s.setFloat64([vr["attack.loss"]], [1.0])
    jammed = []
    for n in range(1000, 2000):
        s.doStep(n * h, h)
        jammed.append(s.getFloat64([w, rx, lost]))
    held = jammed[10][1]
    assert all(r[2] == 1.0 and r[1] == held for r in jammed[10:]), jammed[10:13]
    assert max(abs(r[0] - jammed[10][0]) for r in jammed[10:]) > 0.5, "the leader moves on"
    with pytest.raises(Exception):
        s.setFloat64([vr["attack.loss"]], [1.5])
    assert any(c == "logStatusError" and "`attack.loss`" in m and "[0, 1]" in m for _, c, m in s.seen), s.seen[-3:]


# -- fmusim of the Reference FMUs and the FMU Compliance Checker (built outside the repo) -------
def tool(env, name):
    path = os.environ.get(env) or shutil.which(name)
    if not path:
        pytest.skip(f"{name} not found (set {env} or put it on PATH; README 'FMI 3.0' says how to build it)")
    return path


def strict(res, ref, atol, rtol, what):
    for n in ref.dtype.names[1:]:
        err = np.abs(res[n] - ref[n])
        assert np.all(err <= atol + rtol * np.abs(ref[n])), f"{what}: {n} max |diff| {err.max():.3g}"


@pytest.mark.parametrize("version", ["3.0", "2.0"])
def test_fmusim_runs_the_golden_case_and_a_replay_from_its_serialized_state(version, fmu_path, fmu3_path, tmp_path):
    fmusim = tool("FMUSIM", "fmusim")
    fmu = fmu3_path if version == "3.0" else fmu_path
    case = GOLDEN / "case1_baseline"
    ref = read_csv(case / "SecureCaev_ref.csv")
    common = ["--interface-type", "cs", "--output-interval", "0.01", "--input-file", str(case / "SecureCaev_in.csv")]
    run = lambda *a: subprocess.run([fmusim, *common, *a, fmu], capture_output=True, text=True, cwd=tmp_path)
    out = run("--stop-time", "600", "--start-value", "defender.mode", "1", "--output-file", "all.csv")
    assert out.returncode == 0, out.stdout + out.stderr
    # fmusim prints 16 significant digits: the golden's strict rule with a 1e-14 relative band.
    full = read_csv(tmp_path / "all.csv")
    strict(full[::20], ref, 1e-12, 1e-14, f"fmusim FMI {version} vs golden")
    if version == "2.0":
        return
    # fmusim's own state round trip: stop at 300 s saving the serialized state, start from it.
    # fmusim hands the state, not its address, to fmi3FreeFMUState; the FMU frees it all the same.
    out = run("--stop-time", "300", "--start-value", "defender.mode", "1", "--output-file", "a.csv",
              "--final-fmu-state-file", "state.bin", "--logging-on")
    assert out.returncode == 0 and "not the address of the variable" in out.stdout, out.stdout + out.stderr
    out = run("--start-time", "300", "--stop-time", "600", "--initial-fmu-state-file", "state.bin",
              "--output-file", "b.csv")
    assert out.returncode == 0, out.stdout + out.stderr
    second = read_csv(tmp_path / "b.csv")
    tail = full[full["time"] >= 300.0 - 1e-9]
    assert len(second) == len(tail)
    # Not bit for bit: fmusim's communication points are 300 + k*h in the second run and k*h in the
    # first, which differ by round-off, and the FMU steps to the points it is given.
    strict(second, tail, 1e-9, 1e-9, "replay from fmusim's state file")
    # Early return allowed changes nothing (the FMU never returns early); event mode is refused.
    out = run("--stop-time", "20", "--early-return-allowed", "--start-value", "defender.mode", "1",
              "--output-file", "early.csv")
    assert out.returncode == 0, out.stdout + out.stderr
    early = read_csv(tmp_path / "early.csv")
    assert np.array_equal(early["d"], full["d"][: len(early)])
    out = run("--stop-time", "1", "--event-mode-used")
    assert out.returncode != 0


def test_the_compliance_checker_finds_nothing_in_the_typed_fmi2_archive(fmu_path, tmp_path):
    checker = tool("FMU_CHECK", "fmuCheck.linux64")
    case = GOLDEN / "case1_none"  # the checker sets no start values: the defaults' case
    out = subprocess.run([checker, "-k", "cs", "-l", "3", "-h", "0.01", "-s", "600", "-n", "0",
                          "-i", str(case / "SecureCaev_in.csv"), "-o", str(tmp_path / "out.csv"), fmu_path],
                         capture_output=True, text=True, cwd=tmp_path)
    text = out.stdout + out.stderr
    assert out.returncode == 0, text
    assert "0 warning(s) and error(s)" in text and "0 Warning(s)" in text and "0 Error(s)" in text, text
    res = read_csv(tmp_path / "out.csv")
    assert abs(res["time"][-1] - 600.0) < 1e-6
    np.testing.assert_allclose(res["d"][-1], read_csv(case / "SecureCaev_ref.csv")["d"][-1], rtol=1e-9)
