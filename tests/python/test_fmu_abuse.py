"""Hostile but fair use of the FMU through FMPy: in-range parameters that are too stiff for the
internal step, inputs that overflow, a forged state blob and a wrong GUID. Each is an error
with the reason in the host's log, never fmi2OK with a wrong or NaN result (SPEC §9, §11)."""

import struct

import numpy as np
import pytest
from fmpy import extract, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

WRONG_GUID = "{00000000-0000-0000-0000-000000000000}"


class Host:
    """An FMU2Slave whose log messages are kept."""

    def __init__(self, fmu_path, model_description, tmp_path, guid=None, instantiate=True):
        self.messages = []

        def logger(component, instance, status, category, message):
            self.messages.append(message.decode().replace("%%", "%"))

        self.cb = fmi2CallbackFunctions()
        self.cb.logger = fmi2CallbackLoggerTYPE(logger)
        self.cb.allocateMemory = defaultCallbacks.allocateMemory
        self.cb.freeMemory = defaultCallbacks.freeMemory
        unzip = extract(fmu_path, str(tmp_path / f"u{id(self)}"))
        self.vrs = {v.name: v.valueReference for v in model_description.modelVariables}
        self.s = FMU2Slave(guid=guid or model_description.guid, unzipDirectory=unzip,
                           modelIdentifier="SecureCaev", instanceName="abuse")
        if instantiate:
            self.s.instantiate(loggingOn=False, callbacks=self.cb)

    def start(self, **params):
        self.s.setupExperiment(startTime=0.0)
        self.s.enterInitializationMode()
        for name, value in params.items():
            self.s.setReal([self.vrs[name]], [value])
        self.s.exitInitializationMode()

    def get(self, name):
        return self.s.getReal([self.vrs[name]])[0]


@pytest.mark.parametrize("name, value, bound", [
    ("vehicle.tau", 0.004, "vehicle.tau ≥ 0.005745 s"),
    ("vehicle.tau", 0.0036, "vehicle.tau ≥ 0.005745 s"),
    ("vehicle.tau", 0.0035, "vehicle.tau ≥ 0.005745 s"),
    ("residual.lambda", 280.0, "residual.lambda ≤ 278.5 1/s"),
    ("residual.lambda", 300.0, "residual.lambda ≤ 278.5 1/s"),
    ("residual.observer_gain", 1e6, "residual.observer_gain ≤ 1.113"),
    ("battery.anode.diffusivity", 1e300, "battery.anode.diffusivity ≤ 6.551e-13 m2/s"),
])
def test_stiff_parameters_are_refused_with_the_bound(fmu_path, model_description, tmp_path, name, value, bound):
    h = Host(fmu_path, model_description, tmp_path)
    with pytest.raises(FMICallException):
        h.start(**{name: value})
    assert any("too stiff" in m and bound in m for m in h.messages), h.messages
    h.s.freeInstance()


def test_simulate_fmu_raises_instead_of_returning_nan(fmu_path):
    # λ ≥ 300 drove r_v to ±1e305 and NaN with fmi2OK on every step of fmpy.simulate_fmu.
    with pytest.raises(Exception):
        simulate_fmu(fmu_path, fmi_type="CoSimulation", stop_time=60.0, output_interval=0.01,
                     start_values={"residual.lambda": 300.0, "defender.mode": 1})
    # Just inside the bound the same run is fine and its residual stays at round-off.
    res = simulate_fmu(fmu_path, fmi_type="CoSimulation", stop_time=60.0, output_interval=0.01,
                       start_values={"residual.lambda": 278.5, "defender.mode": 1})
    assert np.all(np.isfinite(res["r_v"])) and np.max(np.abs(res["r_v"])) < 1e-9
    assert res["min_margin"][-1] >= -1e-9


def test_overflowing_inputs_and_parameters_are_errors(fmu_path, model_description, tmp_path):
    # ΔI = 1e155: r_b = inf, v_hat = -inf with fmi2OK before.
    h = Host(fmu_path, model_description, tmp_path)
    h.start()
    h.s.setReal([h.vrs["attack.delta_i"]], [1e155])
    with pytest.raises(FMICallException):
        h.s.doStep(0.0, 0.01)
    assert "V_hat became non-finite" in h.messages[-1], h.messages
    h.s.freeInstance()
    # leader.initial_speed = 1e308 and a noise bias of 1e308: NaN r_v before.
    for name in ["leader.initial_speed", "noise.gap.bias"]:
        h = Host(fmu_path, model_description, tmp_path)
        with pytest.raises(FMICallException):
            h.start(**{name: 1e308})
            for n in range(100):
                h.s.doStep(n * 0.01, 0.01)
                assert np.isfinite(h.get("r_v"))
        assert "non-finite" in h.messages[-1], h.messages
        h.s.freeInstance()


def test_steps_below_the_lower_bound_are_refused(fmu_path, model_description, tmp_path):
    h = Host(fmu_path, model_description, tmp_path)
    with pytest.raises(FMICallException):
        h.start(**{"solver.internal_step": 1e-300})
    assert "[1e-6, 1]" in h.messages[-1], h.messages
    h.s.freeInstance()


def fnv1a64(data):
    x = 0xCBF29CE484222325
    for b in data:
        x = ((x ^ b) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return x


def test_a_forged_nan_state_is_refused_even_with_a_valid_checksum(fmu_path, model_description, tmp_path):
    h = Host(fmu_path, model_description, tmp_path)
    h.start()
    for n in range(200):
        h.s.doStep(n * 0.01, 0.01)
    blob = bytearray(h.s.serializeFMUstate(h.s.getFMUstate()))
    # Payload after the 28-byte header: GUID, FMI major version, phase, flags, four times, the
    # clock count, the last successful time, host parameters, every input, model parameters,
    # model start time, then the model state (its time, then the continuous state x, whose x[0]
    # is the gap d).
    params = sum(1 for v in model_description.modelVariables if v.causality == "parameter")
    inputs = sum(1 for v in model_description.modelVariables if v.causality == "input")
    x0 = 28 + 16 + 3 + 4 * 8 + 8 + 8 + 8 * params + 8 * inputs + 8 * params + 8 + 8
    assert struct.unpack_from("<d", blob, x0)[0] == h.get("d"), "the layout is the one described"
    struct.pack_into("<d", blob, x0, float("nan"))
    struct.pack_into("<Q", blob, 20, fnv1a64(bytes(blob[:20]) + bytes(blob[28:])))
    with pytest.raises(FMICallException):
        h.s.deSerializeFMUstate(bytes(blob))
    assert "continuous state[0] = NaN is not finite" in h.messages[-1], h.messages
    h.s.freeInstance()


def test_a_wrong_guid_is_logged_with_both_guids(fmu_path, model_description, tmp_path):
    # It said only "fmi2Instantiate returned NULL" to the user; the FMU tells the host's logger.
    h = Host(fmu_path, model_description, tmp_path, guid=WRONG_GUID, instantiate=False)
    with pytest.raises(Exception):
        h.s.instantiate(loggingOn=False, callbacks=h.cb)
    assert any(WRONG_GUID in m and model_description.guid in m for m in h.messages), h.messages
