"""Campaigns on a local Ray cluster (2 CPUs): the merged result is bitwise the single-process
`caev campaign run`, a rerun resumes from completed shards, and a worker killed mid-campaign
is retried and resumed to the same complete result."""

import os
import signal
import subprocess
import threading
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
# This checkout's caev (the installed package runs whichever binary it is given).
CAEV = str(ROOT / "target" / "release" / "caev")

ray = pytest.importorskip("ray")
pq = pytest.importorskip("pyarrow.parquet")

from secure_caev import campaign, ray_driver  # noqa: E402

SPEC = """
[run]
stop_time = {stop}
criterion = "collision"
shards = {shards}
[axes]
delta_a = {{ from = 0.0, to = 16.0, count = {na} }}
delta_i = {{ from = 0.0, to = -50.0, count = 5 }}
kind = ["step", "sine"]
defender = ["off", "oracle"]
[record]
metrics = ["min:d", "max:current"]
"""


@pytest.fixture(scope="module")
def cluster():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def write_spec(tmp_path, stop, shards, na):
    p = tmp_path / "spec.toml"
    p.write_text(SPEC.format(stop=stop, shards=shards, na=na))
    return p


def single(spec, out, fmu):
    subprocess.run(
        [campaign.find_caev(CAEV), "campaign", "run", str(spec), "--out", str(out), "--fmu", fmu],
        check=True,
        capture_output=True,
    )
    return (out / "results.csv").read_bytes()


def test_ray_merge_equals_single_process_and_resumes(cluster, fmu_path, tmp_path):
    spec = write_spec(tmp_path, stop=2.0, shards=4, na=9)
    ref = single(spec, tmp_path / "single", fmu_path)
    r = ray_driver.run_campaign(spec, tmp_path / "ray", fmu_path, caev=CAEV)
    assert r["plan"]["scenarios"] == 2 * 2 * 9 * 5 and r["shards_run"] == 4
    assert r["paths"]["csv"].read_bytes() == ref
    table = pq.read_table(r["paths"]["parquet"])
    assert table.equals(campaign.load(r["paths"]["csv"]))
    assert table.num_rows == 180 and len(set(table["key"].to_pylist())) == 180
    # Physics: no attack is safe; a scenario that collides is marked unsafe with d ≤ 0.
    rows = table.to_pylist()
    assert all(x["status"] == "safe" for x in rows if x["delta_a"] == 0 and x["delta_i"] == 0)
    assert all(x["min_gap"] <= 0 for x in rows if x["status"] == "unsafe")
    # A rerun resumes from the completed shards: nothing is submitted.
    again = ray_driver.run_campaign(spec, tmp_path / "ray", fmu_path, caev=CAEV)
    assert again["shards_run"] == 0 and again["paths"]["csv"].read_bytes() == ref


def test_killed_worker_is_retried_and_the_result_is_complete(cluster, fmu_path, tmp_path):
    spec = write_spec(tmp_path, stop=20.0, shards=2, na=60)
    ref = single(spec, tmp_path / "single", fmu_path)
    out, pids = tmp_path / "ray", tmp_path / "pids"
    result = {}

    def drive():
        result["r"] = ray_driver.run_campaign(spec, out, fmu_path, caev=CAEV, pid_dir=pids, parquet=False)

    th = threading.Thread(target=drive)
    th.start()
    log = out / "shard-0-of-2.log"
    deadline = time.time() + 120
    victim = None
    while time.time() < deadline and victim is None:
        files = sorted(pids.glob("shard-0.*.pid")) if pids.exists() else []
        if files and log.exists() and log.read_text().count("\n") > 20:
            victim = int(files[0].read_text())
        time.sleep(0.05)
    assert victim is not None, "shard 0 never started"
    assert not (out / "shard-0-of-2.csv").exists(), "killed too late: the shard had finished"
    os.kill(victim, signal.SIGKILL)
    th.join(timeout=300)
    assert not th.is_alive()
    # The shard ran again in a new worker, which resumed the log.
    assert len(list(pids.glob("shard-0.*.pid"))) >= 2
    assert result["r"]["paths"]["csv"].read_bytes() == ref


@pytest.mark.parametrize("transient, calls", [(False, 1), (True, 4)])
def test_a_refused_shard_fails_once_and_a_killed_one_is_retried(monkeypatch, transient, calls):
    """caev refusing a shard fails the same way on every try: no retry; a caev killed by a
    signal is retried (max_retries = 3)."""
    seen = []

    def fail(*args, **kwargs):
        seen.append(args)
        raise campaign.ShardError("shard 0/1: error: refused", transient=transient)

    monkeypatch.setattr(campaign, "run_shard", fail)
    with pytest.raises(campaign.ShardError, match="refused"):
        ray_driver._task("s.toml", 0, 1, "out", "x.fmu", 1, CAEV, None, retries=3)
    assert len(seen) == calls


def test_the_driver_prints_a_shards_failure_once_without_a_traceback(cluster, fmu_path, tmp_path, capsys):
    spec = tmp_path / "bad.toml"
    spec.write_text('[run]\nstop_time = 1.0\n[axes]\ndefender = ["off"]\n[axes.params]\n"no.such" = [1.0]\n')
    rc = ray_driver.main([str(spec), "--out", str(tmp_path / "o"), "--fmu", fmu_path, "--caev", CAEV])
    err = capsys.readouterr().err
    assert rc == 1
    assert err.startswith("error: shard 0/1: error: ") and "no.such" in err, err
    assert "Traceback" not in err and err.count("error: shard") == 1, err
