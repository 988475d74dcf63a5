"""Attack campaigns from Python: plan, run one shard with the ``caev`` binary, merge, load.

The scenario space, keys, sharding and the bitwise merge live in the ``caev campaign`` command
(harness/src/campaign); this module calls it and converts the merged CSV to Parquet with
pyarrow. ``secure_caev.ray_driver`` fans the shards out on Ray with these functions.
"""

from __future__ import annotations

import ctypes
import json
import os
import shutil
import signal
import subprocess
from pathlib import Path

# The checkout root (harness/python/secure_caev/campaign.py), for its target/release/caev.
ROOT = Path(__file__).resolve().parents[3]


def find_caev(caev: str | os.PathLike | None = None) -> str:
    """The ``caev`` binary: the argument, ``$CAEV_BIN``, ``caev`` on PATH, or this checkout's
    ``target/release/caev``."""
    for c in (caev, os.environ.get("CAEV_BIN"), shutil.which("caev"), ROOT / "target" / "release" / "caev"):
        if c and Path(c).is_file():
            return str(c)
    raise FileNotFoundError(
        "no caev binary: build it (cargo build --release -p caev-harness) or set CAEV_BIN"
    )


def plan(spec: str | os.PathLike, shards: int | None = None, caev=None) -> dict:
    """``caev campaign plan --json``: scenarios, shards, per_shard counts, result columns."""
    cmd = [find_caev(caev), "campaign", "plan", str(spec), "--json"]
    if shards is not None:
        cmd += ["--shards", str(shards)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise ValueError(r.stderr.strip())
    return json.loads(r.stdout)


def shard_file(out: str | os.PathLike, index: int, count: int) -> Path:
    return Path(out) / ("results.csv" if count == 1 else f"shard-{index}-of-{count}.csv")


def _die_with_parent():
    # Linux: the caev child is killed with its parent (a killed Ray worker leaves no orphan
    # writing to the shard log while the retried task resumes it).
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except OSError:
        pass


def run_shard(spec, index: int, count: int, out, fmu, threads: int | None = 1, caev=None) -> Path:
    """Run shard ``index`` of ``count`` with ``caev campaign run`` (resuming from its log);
    returns its sorted result file. Raises RuntimeError with caev's message on failure."""
    cmd = [find_caev(caev), "campaign", "run", str(spec), "--out", str(out), "--fmu", str(fmu)]
    if count > 1:
        cmd += ["--shard", f"{index}/{count}"]
    if threads:
        cmd += ["--threads", str(threads)]
    r = subprocess.run(cmd, capture_output=True, text=True, preexec_fn=_die_with_parent)
    if r.returncode != 0:
        raise ShardError(f"shard {index}/{count}: {r.stderr.strip()[-2000:]}", transient=r.returncode < 0)
    return shard_file(out, index, count)


class ShardError(RuntimeError):
    """``caev campaign run`` failed on a shard: ``transient`` when it was killed by a signal
    (a rerun may succeed), else it refused with a message (a rerun fails the same way)."""

    def __init__(self, message: str, transient: bool = False):
        super().__init__(message)
        self.transient = transient


def merge(spec, out, count: int, caev=None, parquet: bool = True) -> dict:
    """``caev campaign merge`` into ``results.csv`` (bitwise the unsharded run), then
    ``results.parquet`` with pyarrow. Returns the paths."""
    if count > 1:
        r = subprocess.run(
            [find_caev(caev), "campaign", "merge", str(spec), "--out", str(out), "--shards", str(count)],
            capture_output=True,
            text=True,
        )
        if r.returncode != 0:
            raise RuntimeError(r.stderr.strip())
    paths = {"csv": Path(out) / "results.csv"}
    if parquet:
        import pyarrow.parquet as pq

        paths["parquet"] = Path(out) / "results.parquet"
        pq.write_table(load(paths["csv"]), paths["parquet"])
    return paths


def load(path):
    """A result file (CSV or Parquet) as a pyarrow Table (key and names as strings)."""
    import pyarrow as pa
    import pyarrow.csv as pcsv
    import pyarrow.parquet as pq

    path = Path(path)
    if path.suffix == ".parquet":
        return pq.read_table(path)
    strings = ["key", "defender", "leader", "kind", "status"]
    opts = pcsv.ConvertOptions(column_types={c: pa.string() for c in strings})
    return pcsv.read_csv(path, convert_options=opts)
