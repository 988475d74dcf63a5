"""Through the packed FMU (FMPy): the quiet-without-an-attack check of the shipped defenders.

Attack-free whole cycles (US06, UDDS, HWFET; the constant leader at 20 m/s for 300 s) with
typical sensor noise (seed 4), each shipped defender with the detector off (threshold 0) and at
the study's threshold; min(d - d_r) against the undefended run's, and rms u_RL. Writes
`fmu_quiet.md` next to this file.

    python3 docs/results/defenders/fmu_check.py dist/SecureCaev.fmu
"""

import sys
from pathlib import Path

import numpy as np
from fmpy import simulate_fmu

TYPICAL = {"gap": 0.1, "speed": 0.05, "accel": 0.05, "pred_speed": 0.05, "pred_accel": 0.05,
           "voltage": 0.002, "current": 0.1}
LEADERS = [("us06", 0, 600.0), ("udds", 1, 1369.0), ("hwfet", 2, 765.0), ("constant", 3, 300.0)]
DEFENDERS = [("baseline", 1), ("ppo", 3), ("ppo_paper", 5)]
THRESHOLD = 0.3


def run(fmu, leader, stop, mode, threshold):
    start = {f"noise.{ch}.sigma": s for ch, s in TYPICAL.items()}
    start.update({"noise.seed": 4, "leader.profile": leader, "defender.mode": mode,
                  "defender.threshold": threshold})
    if leader == 3:
        start["leader.initial_speed"] = 20.0
    r = simulate_fmu(fmu, start_values=start, stop_time=stop, output_interval=0.1,
                     output=["u_rl", "min_margin"])
    return float(r["min_margin"][-1]), float(np.sqrt(np.mean(r["u_rl"] ** 2)))


def main(fmu):
    lines = ["Through the FMU (FMPy), attack-free, typical noise (seed 4); Δ margin = min(d − d_r) − the "
             "undefended run's (target ≥ −0.02 m), target rms u_RL ≤ 0.1 m/s².", "",
             "| leader | defender | θ [m/s²] | min(d − d_r) [m] | Δ margin [m] | rms u_RL [m/s²] | verdict |",
             "|---|---|---|---|---|---|---|"]
    for name, code, stop in LEADERS:
        off, _ = run(fmu, code, stop, 0, 0.0)
        lines.append(f"| {name} | off | – | {off:.3f} | 0.000 | 0.000 | – |")
        for dname, mode in DEFENDERS:
            for th in (0.0, THRESHOLD):
                m, rms = run(fmu, code, stop, mode, th)
                ok = m - off >= -0.02 and rms <= 0.1
                lines.append(f"| {name} | {dname} | {th} | {m:.3f} | {m - off:.3f} | {rms:.3f} | "
                             f"{'met' if ok else 'not met'} |")
    out = Path(__file__).with_name("fmu_quiet.md")
    out.write_text("## Through the FMU\n\n" + "\n".join(lines) + "\n", encoding="utf-8")
    print(out.read_text(encoding="utf-8"))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "dist/SecureCaev.fmu")
