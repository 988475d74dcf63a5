"""Attack campaigns on Ray: one Ray task per shard, each running the ``caev`` binary on it.

    python -m secure_caev.ray_driver SPEC --out DIR [--shards N] [--address ADDR]

Why the binary and not the FMU from Python: a task running ``caev campaign run --shard`` steps
the FMU from Rust (thousands of scenarios/s per core) while FMPy's Python loop around the same
FMU is far slower per scenario (BENCHMARKS.md, "Campaigns").

Fault tolerance: a task that is lost (its worker or node dies) or whose caev is killed by a
signal is retried up to ``max_retries`` times; caev resumes the shard from its log, so a retry
only runs what the lost attempt had not finished. A shard caev refuses (a bad spec, FMU or
results file: the same on every try) fails the campaign at once with caev's message. Shards whose result file exists are not
submitted again (a rerun of the driver resumes from completed shards). The driver writes
the bytes each task returns as the shard's file, so on a cluster only the driver's folder
needs to hold the results; the merge is ``caev campaign merge`` (bitwise the single-process
result) followed by a Parquet copy.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from . import campaign


def _task(spec, index, count, out, fmu, threads, caev, pid_dir, retries=3):
    if pid_dir:
        Path(pid_dir).mkdir(parents=True, exist_ok=True)
        (Path(pid_dir) / f"shard-{index}.{os.getpid()}.pid").write_text(str(os.getpid()))
    for attempt in range(retries + 1):
        try:
            path = campaign.run_shard(spec, index, count, out, fmu, threads=threads, caev=caev)
            return index, path.read_bytes()
        except campaign.ShardError as e:
            if not e.transient or attempt == retries:
                raise


def _cause(e: BaseException) -> str:
    """The message of a failure, unwrapped from Ray's task error (which adds a traceback)."""
    cause = getattr(e, "cause", None)
    return str(cause if isinstance(cause, BaseException) else e)


def _init(ray, address, num_cpus):
    address = address or os.environ.get("RAY_ADDRESS")
    if address:
        ray.init(address=address)
    else:
        # A local cluster: no dashboard (its agents take CPU from the tasks on a small machine).
        ray.init(num_cpus=num_cpus, include_dashboard=False)


def run_campaign(
    spec,
    out,
    fmu,
    shards: int | None = None,
    address: str | None = None,
    num_cpus: int | None = None,
    max_retries: int = 3,
    threads_per_task: int = 1,
    caev=None,
    parquet: bool = True,
    pid_dir=None,
) -> dict:
    """Run a campaign on Ray (connecting to ``address``/``$RAY_ADDRESS``, or starting a local
    cluster with ``num_cpus``) and merge it. Returns the plan, the merged paths and timings."""
    import ray

    spec, out, fmu = Path(spec).resolve(), Path(out).resolve(), Path(fmu).resolve()
    caev = campaign.find_caev(caev)
    if not ray.is_initialized():
        _init(ray, address, num_cpus)
    p = campaign.plan(spec, shards, caev=caev)
    n = p["shards"]
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    todo = [i for i in range(n) if not campaign.shard_file(out, i, n).exists()]
    # The task and this package's helpers travel by value: workers (on any node) need Ray,
    # the caev binary and the FMU, not this package.
    for m in (campaign, sys.modules[__name__]):
        ray.cloudpickle.register_pickle_by_value(m)
    # Ray retries lost tasks; _task retries a killed caev; an exception is not retried.
    task = ray.remote(_task).options(num_cpus=threads_per_task, max_retries=max_retries, retry_exceptions=False)
    refs = [
        task.remote(str(spec), i, n, str(out), str(fmu), threads_per_task, caev, pid_dir and str(pid_dir), max_retries)
        for i in todo
    ]
    while refs:
        done, refs = ray.wait(refs, num_returns=1)
        i, data = ray.get(done[0])
        dest = campaign.shard_file(out, i, n)
        tmp = dest.with_suffix(".csv.part")
        tmp.write_bytes(data)
        tmp.replace(dest)
    t_run = time.perf_counter() - t0
    paths = campaign.merge(spec, out, n, caev=caev, parquet=parquet)
    return {
        "plan": p,
        "paths": paths,
        "shards_run": len(todo),
        "run_seconds": t_run,
        "total_seconds": time.perf_counter() - t0,
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("spec")
    ap.add_argument("--out", default="out/campaign-ray")
    ap.add_argument("--fmu", help="the FMU (default: the one the package carries, secure_caev.paths().fmu)")
    ap.add_argument("--shards", type=int, help="default: the spec's run.shards")
    ap.add_argument("--address", help="Ray cluster (default: $RAY_ADDRESS, else a local one)")
    ap.add_argument("--num-cpus", type=int, help="CPUs of a local cluster")
    ap.add_argument("--max-retries", type=int, default=3)
    ap.add_argument(
        "--threads-per-task",
        type=int,
        default=1,
        help="rayon threads (and Ray CPUs) per shard task: a node's cores on a cluster",
    )
    ap.add_argument("--repeat", type=int, default=1, help="with --bench: alternate the two runs this often")
    ap.add_argument("--caev", help="the caev binary (default: $CAEV_BIN, PATH, target/release)")
    ap.add_argument(
        "--bench",
        action="store_true",
        help="also run the spec single-process (caev campaign run) and print both rates",
    )
    a = ap.parse_args(argv)
    if a.fmu is None:
        from secure_caev.files import paths

        a.fmu = str(paths().fmu)
    if not a.bench:
        try:
            r = run_campaign(
                a.spec, a.out, a.fmu, a.shards, a.address, a.num_cpus, a.max_retries, a.threads_per_task, a.caev
            )
        except Exception as e:  # a shard's failure, printed once with its cause (no traceback)
            print(f"error: {_cause(e)}", file=sys.stderr)
            return 1
        s = r["plan"]["scenarios"]
        print(
            f"{r['paths']['csv']}: {s} scenarios in {r['plan']['shards']} shards ({r['shards_run']} run) "
            f"in {r['total_seconds']:.2f} s ({s / r['total_seconds']:.0f} scenarios/s, merge included)"
        )
        return 0
    # The benchmark: the same spec single-process (`caev campaign run`, all cores) and through
    # Ray (cluster already up, merge included), alternated; medians and their ratio.
    import shutil
    import statistics
    import subprocess

    import ray

    _init(ray, a.address, a.num_cpus)
    single_t, ray_t, same = [], [], True
    for k in range(a.repeat):
        d = Path(a.out) / f"rep{k}"
        shutil.rmtree(d, ignore_errors=True)
        t0 = time.perf_counter()
        subprocess.run(
            [campaign.find_caev(a.caev), "campaign", "run", a.spec, "--out", str(d / "single"), "--fmu", a.fmu],
            check=True,
            capture_output=True,
        )
        single_t.append(time.perf_counter() - t0)
        r = run_campaign(
            a.spec, d / "ray", a.fmu, a.shards, max_retries=a.max_retries,
            threads_per_task=a.threads_per_task, caev=a.caev, parquet=False,
        )
        ray_t.append(r["total_seconds"])
        same &= (d / "single" / "results.csv").read_bytes() == r["paths"]["csv"].read_bytes()
        n = r["plan"]["scenarios"]
        print(f"rep {k}: single {n / single_t[-1]:.0f} scenarios/s, Ray {n / ray_t[-1]:.0f} scenarios/s", flush=True)
    ms, mr = statistics.median(single_t), statistics.median(ray_t)
    print(
        f"{n} scenarios, {r['plan']['shards']} shards, {a.threads_per_task} threads per task, {a.repeat} runs each: "
        f"single process median {n / ms:.0f} scenarios/s, Ray median {n / mr:.0f} scenarios/s "
        f"(merge included); ratio {ms / mr:.3f}; results bitwise equal: {same}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
