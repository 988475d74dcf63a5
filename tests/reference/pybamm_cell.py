"""Cell reference traces from PyBaMM: the project's SPM against the field's reference.

PyBaMM's `SPM()` with its default options and `ParameterValues("Ramadass2004")`, on a fine
radial mesh with tight IDAKLU tolerances, driven by the current profiles in
`tests/reference/cell/<case>/current.csv` (time [s], current [A], > 0 discharge, linear
interpolation; the profile's breakpoints are passed to the solver as `t_eval`, so it restarts at
every kink). Writes, per case, `pybamm.csv` (time, current, voltage, cs_anode, cs_cathode) and
`provenance.json` (versions, options, mesh, tolerances, parameter values used, cut-off time and
PyBaMM's own mesh error: the same run on a mesh half as fine).

Regenerate (needs `pip install -r tests/reference/requirements.txt` in a separate venv):

    python tests/reference/pybamm_cell.py            # profiles + PyBaMM traces
    caev verify --battery --convergence              # our shells study -> tolerance.json

The comparison itself (`caev verify --battery`) needs neither Python nor PyBaMM.
"""

import json
import platform
import sys
from pathlib import Path

import numpy as np
import pybamm

ROOT = Path(__file__).resolve().parent / "cell"
FINE = 200  # radial finite volumes per particle (PyBaMM's default is 20)
COARSE = 100  # the second mesh, for PyBaMM's own mesh error
RTOL = 1e-10
ATOL = 1e-10
RAMP = 1e-3  # s: a current step is a linear ramp this long (our profiles interpolate linearly)


def steps(levels_durations):
    """A piecewise-constant profile as (time, current) samples with RAMP-long edges."""
    t, rows = 0.0, []
    for k, (i, dur) in enumerate(levels_durations):
        rows.append((t if k == 0 else t + RAMP, i))
        t += dur
        rows.append((t, i))
    return rows


def profiles():
    """The reference profiles: name -> (samples, end time, stop at the cut-off)."""
    pulse = []
    for _ in range(15):
        pulse += [(10.0, 10.0), (0.0, 10.0), (-10.0, 10.0), (0.0, 10.0)]
    rng = np.random.default_rng(15)
    drive = []
    for _ in range(80):
        drive.append((float(np.round(rng.uniform(-12.0, 24.0), 1)), float(rng.integers(2, 9))))
    # A net discharge (mean ≈ 6 A): the cell starts ≈ 0.26 Ah below the 4.2 V limit.
    return {
        "cc_discharge_1a": ([(0.0, 1.0), (20000.0, 1.0)], 20000.0, True),
        "cc_charge_1a": ([(0.0, -1.0), (20000.0, -1.0)], 20000.0, True),
        "pulse_10a": (steps(pulse), 600.0, False),
        "drive_steps": (steps(drive), sum(d for _, d in drive), False),
    }


def simulate(samples, t_end, points, out_dt):
    model = pybamm.lithium_ion.SPM()
    params = pybamm.ParameterValues("Ramadass2004")
    ts = np.array([s[0] for s in samples])
    cur = np.array([s[1] for s in samples])
    params["Current function [A]"] = pybamm.Interpolant(ts, cur, pybamm.t, interpolator="linear")
    var_pts = dict(model.default_var_pts)
    var_pts["r_n"] = points
    var_pts["r_p"] = points
    solver = pybamm.IDAKLUSolver(rtol=RTOL, atol=ATOL)
    sim = pybamm.Simulation(model, parameter_values=params, var_pts=var_pts, solver=solver)
    # The profile's breakpoints are solver stops (restarts at every kink); outputs on a grid.
    stops = np.unique(np.concatenate([ts[ts < t_end], [t_end]]))
    if stops[0] > 0.0:
        stops = np.concatenate([[0.0], stops])
    grid = np.unique(np.concatenate([np.arange(0.0, t_end, out_dt), [t_end]]))
    sol = sim.solve(t_eval=stops, t_interp=grid)
    t = sol["Time [s]"].entries
    cols = {
        "time": t,
        "current": sol["Current [A]"].entries,
        "voltage": sol["Voltage [V]"].entries,
        "cs_anode": sol["X-averaged negative particle surface concentration [mol.m-3]"].entries,
        "cs_cathode": sol["X-averaged positive particle surface concentration [mol.m-3]"].entries,
    }
    charge = sol["Discharge capacity [A.h]"].entries * 3600.0
    # The profile is piecewise linear: the trapezoid rule on its breakpoints (and the end) is exact.
    knots = np.unique(np.concatenate([ts[ts < t[-1]], [0.0, t[-1]]]))
    exact = np.trapezoid(np.interp(knots, ts, cur), knots)
    return cols, sol.termination, float(abs(charge[-1] - exact)), params


def write_csv(path, cols):
    names = list(cols)
    with open(path, "w") as f:
        f.write(",".join(f'"{n}"' for n in names) + "\n")  # cross-check CSV header
        for k in range(len(cols["time"])):
            f.write(",".join(repr(float(cols[n][k])) for n in names) + "\n")


def main():
    for name, (samples, t_end, cutoff) in profiles().items():
        d = ROOT / name
        d.mkdir(parents=True, exist_ok=True)
        with open(d / "current.csv", "w") as f:
            f.write("time,current\n")
            for t, i in samples:
                f.write(f"{t!r},{i!r}\n")
        out_dt = 10.0 if cutoff else 0.5
        fine, term, charge_err, params = simulate(samples, t_end, FINE, out_dt)
        coarse, _, _, _ = simulate(samples, t_end, COARSE, out_dt)
        n = min(len(fine["time"]), len(coarse["time"]))
        mesh_err = {
            k: float(np.max(np.abs(fine[k][:n] - coarse[k][:n]))) for k in ["voltage", "cs_anode", "cs_cathode"]
        }
        t_cut = float(fine["time"][-1]) if cutoff else None
        t_cut_coarse = float(coarse["time"][-1]) if cutoff else None
        write_csv(d / "pybamm.csv", fine)
        used = {
            k: (params[k] if not callable(params[k]) else getattr(params[k], "__name__", str(params[k])))
            for k in sorted(params.keys())
            if "particle" in k or "electrode" in k.lower() or "temperature" in k or "cut-off" in k
            or "electrolyte [mol" in k or "Electrode" in k or "Contact" in k
        }
        used = {k: (v if isinstance(v, (int, float, str)) else str(v)) for k, v in used.items()}
        prov = {
            "source": "PyBaMM",
            "pybamm": pybamm.__version__,
            "numpy": np.__version__,
            "python": platform.python_version(),
            "model": "pybamm.lithium_ion.SPM() (default options)",
            "options": {k: str(v) for k, v in pybamm.lithium_ion.SPM().options.items()},
            "parameter_set": "Ramadass2004",
            "parameters": used,
            "current": "Interpolant (linear) over current.csv; steps are linear ramps of %g s" % RAMP,
            "mesh": {"r_n": FINE, "r_p": FINE, "spatial_method": "FiniteVolume (PyBaMM default)"},
            "solver": {"name": "IDAKLUSolver", "rtol": RTOL, "atol": ATOL, "t_eval": "every profile breakpoint"},
            "output_interval_s": out_dt,
            "stops_at_cutoff": cutoff,
            "termination": term,
            "cutoff_time_s": t_cut,
            "mesh_error": {
                "how": "max |fine - coarse| over the common samples, fine r = %d, coarse r = %d" % (FINE, COARSE),
                "voltage_V": mesh_err["voltage"],
                "cs_anode_mol_m3": mesh_err["cs_anode"],
                "cs_cathode_mol_m3": mesh_err["cs_cathode"],
                "cutoff_time_s": abs(t_cut - t_cut_coarse) if cutoff else None,
            },
            "charge_check_C": {"how": "|PyBaMM discharge capacity - integral of the profile| at the end", "value": charge_err},
            "command": "python tests/reference/pybamm_cell.py",
            "python_executable": sys.version.split()[0],
        }
        (d / "provenance.json").write_text(json.dumps(prov, indent=2) + "\n")
        print(f"{name}: {len(fine['time'])} samples, termination {term}, t_end {fine['time'][-1]:.3f} s, "
              f"mesh error {mesh_err}, charge check {charge_err:.2e} C")


if __name__ == "__main__":
    main()
