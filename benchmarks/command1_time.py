"""Command 1 of the README, timed in a fresh clone: set-up (venv, pinned install) and the study, with the peak
memory; the study's summary (results/study_summary.json) and this timing are kept in benchmarks/results/ as
the numbers the README's table shows (tests/test_study_table.py checks the README against them).

    python benchmarks/command1_time.py [--clone-dir DIR] [--keep]

Clones this repository's HEAD (committed work only) into DIR (default: a temporary folder), runs

    python3 -m venv .venv && .venv/bin/pip install -c requirements.lock -e . && .venv/bin/snakemake --cores 2

there under /usr/bin/time, and writes benchmarks/results/command1_time.json (wall time of the whole command
and of the study alone, peak RSS, the machine) and benchmarks/results/study_summary.json.  Then
``python -m potcal.study_table README.md benchmarks/results/study_summary.json
benchmarks/results/command1_time.json --write`` puts the table in the README.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SETUP = "python3 -m venv .venv && .venv/bin/pip install -q -c requirements.lock -e ."
STUDY = ".venv/bin/snakemake --cores 2"


def machine() -> str:
    cpu = ""
    try:
        cpu = next(line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text().splitlines()
                   if line.startswith("model name"))
    except (OSError, StopIteration):
        cpu = platform.processor()
    return f"{os.cpu_count()} cores, {cpu}".strip(", ")


def timed(command, cwd, log):
    """(wall seconds, peak RSS in MB) of ``command`` run by bash under /usr/bin/time -v."""
    t = time.perf_counter()
    with open(log, "w") as fh:
        proc = subprocess.run(["/usr/bin/time", "-v", "bash", "-c", command], cwd=cwd, stdout=fh,
                              stderr=subprocess.STDOUT)
    wall = time.perf_counter() - t
    text = Path(log).read_text()
    if proc.returncode:
        sys.exit(f"{command!r} failed ({proc.returncode}); see {log}")
    rss = re.search(r"Maximum resident set size \(kbytes\): (\d+)", text)
    return wall, (int(rss.group(1)) / 1024 if rss else None)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--clone-dir", default=None)
    ap.add_argument("--keep", action="store_true", help="keep the clone")
    a = ap.parse_args(argv)
    where = Path(a.clone_dir) if a.clone_dir else Path(tempfile.mkdtemp(prefix="potcal-command1-"))
    if where.exists() and any(where.iterdir()):
        sys.exit(f"--clone-dir {where}: not empty")
    subprocess.run(["git", "clone", "-q", str(ROOT), str(where)], check=True)
    commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=where, capture_output=True, text=True).stdout.strip()
    setup_s, _ = timed(SETUP, where, where / "setup.log")
    study_s, rss = timed(STUDY, where, where / "study.log")
    record = {"command": f"{SETUP} && {STUDY}", "wall_s": setup_s + study_s, "setup_s": setup_s,
              "study_s": study_s, "peak_rss_MB": rss, "machine": machine(), "commit": commit,
              "date": time.strftime("%Y-%m-%d")}
    out = ROOT / "benchmarks" / "results"
    (out / "command1_time.json").write_text(json.dumps(record, indent=1) + "\n")
    shutil.copyfile(where / "results" / "study_summary.json", out / "study_summary.json")
    print(json.dumps(record, indent=1))
    if not a.keep:
        shutil.rmtree(where, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
