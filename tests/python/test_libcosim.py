"""libcosim (OSP, via libcosimpy) loads the FMU and steps 600 s of Case 1."""

import numpy as np
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimObserver import CosimObserver
from libcosimpy.CosimSlave import CosimLocalSlave


def test_libcosim_steps_600_s(fmu_path, vrs, case1_reference):
    ex = CosimExecution.from_step_size(step_size=int(1e7))  # 0.01 s in ns
    idx = ex.add_local_slave(CosimLocalSlave(fmu_path=fmu_path, instance_name="follower"))
    assert idx >= 0
    ex.real_initial_value(idx, vrs["attack.delta_a"], 10.0)
    ex.real_initial_value(idx, vrs["attack.delta_i"], -2.0)
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    assert ex.simulate_until(target_time=int(600e9))
    names = ["d", "w", "voltage", "cs_anode", "min_margin"]
    got = obs.last_real_values(idx, [vrs[n] for n in names])
    ref = case1_reference[-1]
    for n, v in zip(names, got):
        np.testing.assert_allclose(v, ref[n], rtol=1e-9, atol=1e-12, err_msg=n)
