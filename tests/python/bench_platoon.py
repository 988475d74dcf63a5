"""Wall time of one platoon package through `caev platoon`'s master and through libcosim, measured
alternately in one run (BENCHMARKS.md, "Platoon master").

    python tests/python/bench_platoon.py [N] [REPEATS]

Writes a platoon of N (default 100) followers, 600 s at 0.01 s (US06, Case 1 on follower 1,
baseline defenders) with `caev platoon --write-only`, then times REPEATS (default 3) runs of
`caev platoon --run … --no-signals` (whole process: package read, FMU load, N instances, 60 000
steps) and of libcosimpy `from_ssp_file` + `simulate_until(600 s)`, and prints the medians.
"""

import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

ROOT = Path(__file__).resolve().parents[2]
CAEV = ROOT / "target" / "release" / "caev"


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 100
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    fmu = ROOT / "dist" / "SecureCaev.fmu"
    out = Path(tempfile.mkdtemp(prefix="caev-bench-platoon-"))
    subprocess.run([str(CAEV), "platoon", "--fmu", str(fmu), "-n", str(n), "--attack", "1=10,-2",
                    "--defender", "baseline", "--write-only", "--out", str(out)], check=True,
                   stdout=subprocess.DEVNULL)
    ssp = out / "platoon.ssp"
    log_output_level(CosimLogLevel.ERROR)
    ours, theirs, ours_cpu, theirs_cpu = [], [], [], []

    def children_cpu():
        r = resource.getrusage(resource.RUSAGE_CHILDREN)
        return r.ru_utime + r.ru_stime

    for _ in range(repeats):
        c0, t0 = children_cpu(), time.perf_counter()
        subprocess.run([str(CAEV), "platoon", "--run", str(ssp), "--no-signals", "--out", str(out / "run")],
                       check=True, stdout=subprocess.DEVNULL)
        ours.append(time.perf_counter() - t0)
        ours_cpu.append(children_cpu() - c0)
        c0, t0 = time.process_time(), time.perf_counter()
        ex = CosimExecution.from_ssp_file(ssp_path=str(ssp), step_size=None)
        assert ex.simulate_until(target_time=int(600e9))
        theirs.append(time.perf_counter() - t0)
        theirs_cpu.append(time.process_time() - c0)
        del ex
    med = statistics.median
    print(f"N = {n}, 600 s at 0.01 s, {repeats} runs each; load average before: {open('/proc/loadavg').read().split()[0]}")
    for name, wall, cpu in [("caev master", ours, ours_cpu), ("libcosim   ", theirs, theirs_cpu)]:
        print(f"{name} wall [s]:", ", ".join(f"{x:.2f}" for x in wall), f"median {med(wall):.2f};",
              "CPU [s]:", ", ".join(f"{x:.2f}" for x in cpu), f"median {med(cpu):.2f}")
    print(f"libcosim / caev: wall {med(theirs) / med(ours):.2f}, CPU {med(theirs_cpu) / med(ours_cpu):.2f}")


if __name__ == "__main__":
    main()
