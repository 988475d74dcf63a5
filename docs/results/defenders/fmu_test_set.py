"""Through the packed FMU (FMPy): the study's held-out test-set episodes, against the in-core numbers.

`fmu_episodes.json` (written by `caev train --preset recommended --fmu-episodes 48 --out
docs/results/defenders`) holds the first test-set episodes as the FMU runs them: the start values
that differ from the model's defaults (the environment's settings, the leader, the plant's
deviation from the nominal model, the sensor noise, the detector threshold) and the attack inputs
at every agent sample. Each episode is run here with the baseline (defender.mode 1) and the
embedded recommended policy (mode 3, the study's selected seed) on FMPy's FMU2Slave, one internal
step per communication step, and scored as `caev_train::episodes::MetricsAcc` does; the scores
are compared with the study's `per_episode.csv` (rows `baseline` and `ppo (selected seed)`).
Writes `fmu_test_set.md` next to this file.

    python3 docs/results/defenders/fmu_test_set.py dist/SecureCaev.fmu
"""

import csv
import json
import shutil
import sys
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

HERE = Path(__file__).parent
# (defender.mode code, the row name in per_episode.csv)
DEFENDERS = [(1, "baseline"), (3, "ppo (selected seed)")]
# per_episode.csv column, EpisodeMetrics field
COLUMNS = [
    ("∫e² [m²·s]", "ise"),
    ("max |e| [m]", "max_abs_e"),
    ("min(d − d_r) [m]", "min_margin"),
    ("time d < d_r [s]", "unsafe_time"),
    ("peak |I| [A]", "peak_current"),
    ("mean |Δu| [m/s²]", "mean_abs_du"),
    ("rms u_RL [m/s²]", "rms_u"),
    ("charge [Ah]", "charge_ah"),
    ("paper reward []", "paper_reward"),
]


def load_episodes():
    return json.loads((HERE / "fmu_episodes.json").read_text(encoding="utf-8"))


def load_core():
    """{(defender row, episode index): {field: value}} from the study's per_episode.csv."""
    rows = {}
    with open(HERE / "per_episode.csv", encoding="utf-8", newline="") as f:
        for r in csv.DictReader(f):
            rows[(r["defender"], int(r["episode"]))] = {field: float(r[col]) for col, field in COLUMNS}
    return rows


class Runner:
    """One extracted FMU; runs episodes of `fmu_episodes.json` with a chosen defender."""

    def __init__(self, fmu_path):
        self.md = read_model_description(str(fmu_path))
        self.dir = extract(str(fmu_path))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.h = float(self.vars["solver.internal_step"].start)

    def close(self):
        shutil.rmtree(self.dir, ignore_errors=True)

    def _set(self, fmu, name, value):
        v = self.vars[name]
        if v.type == "Real":
            fmu.setReal([v.valueReference], [float(value)])
        elif v.type == "Boolean":
            fmu.setBoolean([v.valueReference], [bool(value)])
        else:
            fmu.setInteger([v.valueReference], [int(value)])

    def run(self, doc, ep, mode):
        """The episode's metrics with defender `mode`, as `MetricsAcc` computes them."""
        ts, steps = doc["sample_time"], doc["steps"]
        sub = round(ts / self.h)
        assert abs(sub * self.h - ts) < 1e-12, "the agent sample is a whole number of internal steps"
        fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                        modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName="episode")
        fmu.instantiate()
        try:
            fmu.setupExperiment(startTime=0.0)
            for name, value in ep["start"].items():
                self._set(fmu, name, value)
            self._set(fmu, "defender.mode", mode)
            fmu.enterInitializationMode()
            fmu.exitInitializationMode()
            vr = {n: self.vars[n].valueReference
                  for n in ("e", "u_rl", "current", "unsafe_gap", "min_margin", "charge")}
            ise = sum_du = sum_u2 = paper = u_prev = 0.0
            max_e = peak_i = unsafe = 0.0
            n = 0
            for k in range(steps):
                for name, samples in ep["inputs"].items():
                    self._set(fmu, name, samples[k])
                for j in range(sub):
                    fmu.doStep(currentCommunicationPoint=(k * sub + j) * self.h, communicationStepSize=self.h)
                    e, current, gap = fmu.getReal([vr["e"], vr["current"], vr["unsafe_gap"]])
                    max_e = max(max_e, abs(e))
                    peak_i = max(peak_i, abs(current))
                    unsafe += self.h if gap > 0.5 else 0.0
                e, u = fmu.getReal([vr["e"], vr["u_rl"]])
                ise += e * e * ts
                sum_du += abs(u - u_prev)
                sum_u2 += u * u
                u_prev = u
                paper += 10.0 if abs(e) <= 1.0 else -1000.0
                n += 1
            min_margin, charge = fmu.getReal([vr["min_margin"], vr["charge"]])
            fmu.terminate()
        finally:
            fmu.freeInstance()
        return {"ise": ise, "max_abs_e": max_e, "min_margin": min_margin, "unsafe_time": unsafe,
                "peak_current": peak_i, "mean_abs_du": sum_du / n, "rms_u": (sum_u2 / n) ** 0.5,
                "charge_ah": charge / 3600.0, "paper_reward": paper}


def rel_diff(a, b):
    return abs(a - b) / max(1.0, abs(b))


def compare(fmu_path, indices=None):
    """[(episode, defender row, fmu metrics, core metrics)] for the episodes `indices` (all)."""
    doc, core = load_episodes(), load_core()
    runner = Runner(fmu_path)
    out = []
    try:
        for ep in doc["episodes"]:
            if indices is not None and ep["episode"] not in indices:
                continue
            for mode, row in DEFENDERS:
                out.append((ep["episode"], row, runner.run(doc, ep, mode), core[(row, ep["episode"])]))
    finally:
        runner.close()
    return out


def main(fmu_path):
    results = compare(fmu_path)
    episodes = sorted({r[0] for r in results})
    lines = [
        "## Through the FMU: the held-out test set",
        "",
        f"The first {len(episodes)} test-set episodes (`fmu_episodes.json`) run through the packed FMU with FMPy "
        "(`fmu_test_set.py`), scored as the study scores them, against the study's in-core `per_episode.csv`. "
        "Largest difference over the episodes, relative to max(1, |in-core value|). The study's peak |I| includes "
        "the initial point with the first action applied, which a host cannot read (its first output after t = 0 is "
        "at the end of the first step): where the peak is there, the FMU's is lower; the last column counts those "
        "runs.",
        "",
        "| defender | " + " | ".join(col.replace("|", "\\|") for col, _ in COLUMNS) + " | runs with the peak \\|I\\| at t = 0 |",
        "|---|" + "---|" * (len(COLUMNS) + 1),
    ]
    for _, row in DEFENDERS:
        mine = [(f, c) for (_, r, f, c) in results if r == row]
        at_zero = [(f, c) for f, c in mine
                   if f["peak_current"] < c["peak_current"] - 1e-9 * max(1.0, abs(c["peak_current"]))]
        later = [(f, c) for f, c in mine if (f, c) not in at_zero]
        worst = [max(rel_diff(f[field], c[field]) for f, c in (later if field == "peak_current" else mine))
                 for _, field in COLUMNS]
        lines.append(f"| {row} | " + " | ".join(f"{w:.1e}" for w in worst) + f" | {len(at_zero)} of {len(mine)} |")
    lines += ["", "Means over these episodes, FMU (in-core):", "",
              "| defender | " + " | ".join(col.replace("|", "\\|") for col, _ in COLUMNS) + " |",
              "|---|" + "---|" * len(COLUMNS)]
    for _, row in DEFENDERS:
        mine = [r for r in results if r[1] == row]
        cells = []
        for _, field in COLUMNS:
            fm = sum(f[field] for (_, _, f, _) in mine) / len(mine)
            cm = sum(c[field] for (_, _, _, c) in mine) / len(mine)
            cells.append(f"{fm:.6g} ({cm:.6g})")
        lines.append(f"| {row} | " + " | ".join(cells) + " |")
    (HERE / "fmu_test_set.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    print("\n".join(lines))


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "dist/SecureCaev.fmu")
