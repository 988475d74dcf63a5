"""Ecos (via ecospy; needs Debian's libtbb12) loads the FMU and steps 600 s of Case 1."""

import numpy as np
from ecospy import EcosSimulation, EcosSimulationStructure


def test_ecos_steps_600_s(fmu_path, case1_reference):
    ss = EcosSimulationStructure()
    ss.add_model("follower", fmu_path)
    ss.add_parameter_set("case1", {"follower::attack.delta_a": 10.0, "follower::attack.delta_i": -2.0})
    with EcosSimulation(structure=ss, step_size=0.01) as sim:
        sim.init(parameter_set="case1")
        sim.step_until(600.0)
        assert abs(sim.get_time() - 600.0) < 1e-6
        ref = case1_reference[-1]
        for n in ["d", "w", "voltage", "cs_anode", "min_margin"]:
            # Ecos accumulates time as t += h; the FMU keeps t0 + n*h, so the run is the same.
            np.testing.assert_allclose(sim.get_real(f"follower::{n}"), ref[n], rtol=1e-9, atol=1e-12,
                                       err_msg=n)
        sim.terminate()
