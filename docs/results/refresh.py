#!/usr/bin/env python3
"""Regenerate docs/results/ from a fresh run of `caev reproduce`.

    python3 docs/results/refresh.py            # build, run caev reproduce, copy, write PROVENANCE.md

Steps: build the harness (`cargo build --release -p caev-harness`, not timed), run
`cargo run --release -p caev-harness -- reproduce --out out/results-refresh` into an emptied
folder (the sweeps resume from their caches, so a reused folder would not be a fresh run), copy
the report, every table it wrote (`*.md`, `*.csv`; no figures, no resume caches) and its
console output (`console.txt`) here, and write
`PROVENANCE.md`: commit, command, machine, date, wall time. Nothing in this folder is edited by
hand; `tests/python/test_results_quoted.py` checks the numbers README.md and docs/ quote against it.

`--from DIR` copies an existing output folder instead of running (its provenance then says so
and gives no wall time); meant for trying the copy step, not for committing.
"""

import argparse
import datetime
import os
import platform
import shutil
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
OUT = ROOT / "out" / "results-refresh"
KEEP = (".md", ".csv", ".txt")
# Run logs and resume caches of the sweeps and campaigns: inputs to a rerun, not results.
SKIP = ("sweep_points.csv", "map_points.csv")
MAX_BYTES = 2_000_000
OWN = {"refresh.py", "PROVENANCE.md"}
# Folders here that other commands write (`caev train --study`: the defenders' evidence, with its
# own PROVENANCE.md): never emptied or copied over by this script.
OTHERS = {"defenders"}


def git(*args):
    return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True, check=True).stdout.strip()


def run_echoed(cmd):
    """Run `cmd` in the checkout, echoing and returning its standard output (the packing
    summary and Case 1's metrics, which `caev reproduce` prints and does not write)."""
    p = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, text=True, encoding="utf-8")
    lines = []
    for line in p.stdout:
        sys.stdout.write(line)
        lines.append(line)
    if p.wait() != 0:
        raise SystemExit(f"{' '.join(cmd)} failed with exit code {p.returncode}")
    return "".join(lines)


def machine():
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} logical cores, {platform.system()} {platform.release()}"


def results(folder):
    """(relative path, path) of every table `caev reproduce` wrote under `folder`, sorted."""
    out = []
    for p in sorted(folder.rglob("*")):
        if p.is_file() and p.suffix in KEEP and p.name not in SKIP:
            if p.stat().st_size > MAX_BYTES:
                raise SystemExit(f"{p}: {p.stat().st_size} bytes, over the {MAX_BYTES}-byte limit of docs/results")
            out.append((p.relative_to(folder), p))
    if not any(rel == Path("report.md") for rel, _ in out):
        raise SystemExit(f"{folder}: no report.md; is it the output folder of `caev reproduce`?")
    return out


def copy(folder):
    for p in sorted(HERE.rglob("*"), reverse=True):
        if p.relative_to(HERE).parts[0] in OWN | OTHERS:
            continue
        p.unlink() if p.is_file() else p.rmdir()
    files = results(folder)
    for rel, src in files:
        dst = HERE / rel
        dst.parent.mkdir(parents=True, exist_ok=True)
        # The report names the FMU by its absolute path on the machine that ran it.
        text = src.read_text(encoding="utf-8").replace(str(ROOT) + os.sep, "")
        dst.write_text(text, encoding="utf-8")
    return files


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--from", dest="source", type=Path, help="copy this existing output folder instead of running")
    a = ap.parse_args(argv)
    commit = git("rev-parse", "HEAD")
    dirty = [line for line in git("status", "--porcelain").splitlines() if "docs/results/" not in line]
    started = datetime.datetime.now(datetime.timezone.utc).replace(microsecond=0)
    command = "cargo run --release -p caev-harness -- reproduce --out out/results-refresh"
    if a.source is None:
        subprocess.run(["cargo", "build", "--release", "-p", "caev-harness"], cwd=ROOT, check=True)
        shutil.rmtree(OUT, ignore_errors=True)
        load = os.getloadavg()[0]
        t0 = time.perf_counter()
        console = run_echoed(command.split())
        wall = f"{time.perf_counter() - t0:.0f} s (load average {load:.1f} at the start)"
        folder = OUT
        (OUT / "console.txt").write_text(console, encoding="utf-8")
    else:
        command = f"(copied from {a.source}, not run by this script)"
        wall = "not measured"
        folder = a.source
    files = copy(folder)
    state = "clean" if not dirty else f"with {len(dirty)} uncommitted change(s) outside docs/results"
    lines = [
        "# Provenance of docs/results",
        "",
        "Written by `python3 docs/results/refresh.py`; do not edit these files by hand, rerun the script.",
        "",
        "| | |",
        "|---|---|",
        f"| commit | `{commit}` ({state}) |",
        f"| command | `{command}` (after `cargo build --release -p caev-harness`) |",
        f"| machine | {machine()} |",
        f"| date | {started.isoformat()} |",
        f"| wall time | {wall} |",
        "",
        "Files (the report, every table `caev reproduce` wrote and its console output; figures and resume caches are left out):",
        "",
        *[f"- `{rel.as_posix()}`" for rel, _ in files],
        "",
    ]
    (HERE / "PROVENANCE.md").write_text("\n".join(lines), encoding="utf-8")
    print(f"{len(files)} files written to {HERE.relative_to(ROOT)}/ ({wall})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
