"""Wall time of FMPy `simulate_fmu` on paper Case 1 (600 s at 0.01 s) and the share of it
spent inside the FMU's fmi2DoStep / fmi2GetReal / fmi2SetReal calls (timed around FMPy's
ctypes calls, so it includes the ctypes marshalling of each call).

    python fmu-src/fmi/benches/fmpy_case1.py dist/SecureCaev.fmu [repeats]
"""

import statistics
import sys
import time

import numpy as np
from fmpy import simulate_fmu
from fmpy.fmi2 import FMU2Slave

fmu = sys.argv[1] if len(sys.argv) > 1 else "dist/SecureCaev.fmu"
repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 3
inp = np.array([(0.0, 10.0, -2.0), (600.0, 10.0, -2.0)],
               dtype=[("time", float), ("attack.delta_a", float), ("attack.delta_i", float)])

inside = {"doStep": 0.0, "getReal": 0.0, "setReal": 0.0}
calls = {k: 0 for k in inside}


def timed(name):
    orig = getattr(FMU2Slave, name)

    def wrapper(self, *a, **kw):
        t0 = time.perf_counter()
        try:
            return orig(self, *a, **kw)
        finally:
            inside[name] += time.perf_counter() - t0
            calls[name] += 1

    return orig, wrapper


walls, shares = [], []
for r in range(repeats):
    t0 = time.perf_counter()
    simulate_fmu(fmu, fmi_type="CoSimulation", stop_time=600.0, output_interval=0.01, input=inp)
    walls.append(time.perf_counter() - t0)
# Second pass with the calls timed (the timing wrappers add a little overhead).
originals = {}
for name in inside:
    originals[name], w = timed(name)
    setattr(FMU2Slave, name, w)
t0 = time.perf_counter()
simulate_fmu(fmu, fmi_type="CoSimulation", stop_time=600.0, output_interval=0.01, input=inp)
wall_timed = time.perf_counter() - t0
for name, f in originals.items():
    setattr(FMU2Slave, name, f)
total_inside = sum(inside.values())
print(f"simulate_fmu Case 1, 600 s at 0.01 s: median wall {statistics.median(walls):.3f} s "
      f"over {repeats} runs ({', '.join(f'{w:.3f}' for w in walls)})")
print(f"timed run: wall {wall_timed:.3f} s, inside FMU calls {total_inside:.3f} s "
      f"({100 * total_inside / wall_timed:.1f} %): " +
      ", ".join(f"{k} {v:.3f} s / {calls[k]} calls" for k, v in inside.items()))
