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


def test_libcosim_platoon_of_two_followers(fmu_path, vrs):
    """Two instances in one process: the second follows the first through the external-leader
    inputs (leader.profile = 4), the way the FMU is meant to be chained into a platoon."""
    ex = CosimExecution.from_step_size(step_size=int(1e7))
    f1 = ex.add_local_slave(CosimLocalSlave(fmu_path=fmu_path, instance_name="follower1"))
    f2 = ex.add_local_slave(CosimLocalSlave(fmu_path=fmu_path, instance_name="follower2"))
    assert ex.integer_initial_value(f2, vrs["leader.profile"], 4)
    assert ex.connect_real_variables(f1, vrs["w"], f2, vrs["leader.w_c"]) == 0
    assert ex.connect_real_variables(f1, vrs["a"], f2, vrs["leader.a_c"]) == 0
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    assert ex.simulate_until(target_time=int(600e9))
    names = ["w", "d", "w_c", "min_margin", "collision"]
    one = dict(zip(names, obs.last_real_values(f1, [vrs[n] for n in names])))
    two = dict(zip(names, obs.last_real_values(f2, [vrs[n] for n in names])))
    # Follower 2 sees follower 1's speed (one communication step late) and stays safe.
    assert abs(two["w_c"] - one["w"]) < 0.1, (one, two)
    assert two["collision"] == 0.0 and two["min_margin"] > -1.0, two
    assert two["d"] > 0.0
