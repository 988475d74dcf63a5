"""Scenarios per CPU-second of the FMU stepped from Python with FMPy (one instance, fmi2Reset
between scenarios): 1-s, 100-step scenarios like harness/campaigns/bench_1e5.toml, oracle
defender. The figure that decided the Ray task runs the caev binary (BENCHMARKS.md).

    python harness/campaigns/fmpy_rate.py dist/SecureCaev.fmu 300
"""
import sys
import time

from fmpy import read_model_description, extract
from fmpy.fmi2 import FMU2Slave
fmu = sys.argv[1]; n = int(sys.argv[2])
md = read_model_description(fmu); d = extract(fmu)
vr = {v.name: v.valueReference for v in md.modelVariables}
slave = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="r")
slave.instantiate()
ins = [vr["attack.delta_a"], vr["attack.delta_i"]]; outs = [vr["min_margin"], vr["d"], vr["current"]]
t0 = time.process_time(); w0 = time.perf_counter()
for k in range(n):
    slave.reset()
    slave.setInteger([vr["defender.mode"]], [2])
    slave.setupExperiment(startTime=0.0, stopTime=1.0)
    slave.enterInitializationMode(); slave.setReal(ins, [0.1 * (k % 50), -(k % 40)]); slave.exitInitializationMode()
    for s in range(100):
        slave.setReal(ins, [0.1 * (k % 50), -(k % 40)])
        slave.doStep(currentCommunicationPoint=s * 0.01, communicationStepSize=0.01)
        y = slave.getReal(outs)
cpu = time.process_time() - t0
print(f"FMPy: {n} scenarios of 100 steps, {n / cpu:.0f} scenarios per CPU-second ({n / (time.perf_counter() - w0):.0f}/s wall)")
