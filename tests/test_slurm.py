"""The workflow on a SLURM cluster (profiles/slurm): the quick study on a single-node cluster started on
this host, its DEM runs as SLURM jobs, its tables byte-identical to a local run's.

    sudo .venv/bin/python -m pytest -m slow tests/test_slurm.py -v

Needs root (the daemons run as SlurmUser=root) and, where slurm-wlm or munge is missing, apt-get: the
test installs Debian's packages (slurm-wlm, munge) then; it skips where it cannot.  The cluster
(tests/cluster/slurm_local.py: munged, slurmctld, slurmd with a generated slurm.conf in a temporary
folder) is stopped at the end, also when a test fails.  About 10 minutes on 2 cores: the quick study
twice (locally, then through SLURM), with one DEM run per job.

What it runs is the documented command, from a copy of the project:
    snakemake --workflow-profile profiles/slurm --configfile config/quick.yaml tests/configs/no_edem.yaml
(several config files after one --configfile: a second --configfile replaces the first) plus two
settings of the executor that this cluster needs and a real one does not: it has no slurmdbd, so the
executor polls job states with squeue (--slurm-status-command squeue; slurm.conf keeps finished jobs
for an hour, MinJobAge=3600) and, the jobs being short, polls from 5 s after a submission on.
`sacct --completion` (the job completion log; SLURM 22.05 has no file-based accounting storage) then
lists the jobs that ran.  (The cluster's bin/srun is first on PATH: see tests/cluster/slurm_local.py.)
"""
import atexit
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from support import ROOT, copy_project

sys.path.insert(0, str(Path(__file__).resolve().parent / "cluster"))
import slurm_local  # noqa: E402

pytestmark = pytest.mark.slow

NO_EDEM = ROOT / "tests" / "configs" / "no_edem.yaml"
CONFIG = ["--configfile", "config/quick.yaml", str(NO_EDEM)]
DEM_RULES = {"pack_pot", "simulate_point"}
TEST_ONLY = ["--slurm-status-command", "squeue", "--slurm-init-seconds-before-status-checks", "5"]


def run_snakemake(work, *args, env=None, timeout=1800):
    """`python -m snakemake ARGS` in work (a project copy), as a user runs it in a clone."""
    t0 = time.time()
    res = subprocess.run([sys.executable, "-m", "snakemake", *args], cwd=work, env=env, capture_output=True,
                         text=True, timeout=timeout)
    res.wall_seconds = time.time() - t0
    return res


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    if os.name != "posix" or os.geteuid() != 0:
        pytest.skip("needs root: installs slurm-wlm and munge with apt-get and runs slurmctld/slurmd as root")
    missing = slurm_local.missing_tools()
    if missing:
        why = slurm_local.can_install()
        if why:
            pytest.skip(f"SLURM tools missing ({', '.join(missing)}) and {why}")
        try:
            slurm_local.install()
        except (subprocess.CalledProcessError, RuntimeError) as e:
            pytest.skip(f"apt-get install slurm-wlm munge failed: {e}")
    c = slurm_local.write_config(tmp_path_factory.mktemp("slurm"))
    atexit.register(slurm_local.stop, c)   # an interrupted session, too
    slurm_local.start(c)
    try:
        yield c
    finally:
        slurm_local.stop(c)


@pytest.fixture(scope="module")
def slurm_run(cluster, tmp_path_factory):
    work = copy_project(tmp_path_factory.mktemp("on_slurm"))
    res = run_snakemake(work, "--workflow-profile", "profiles/slurm", *CONFIG, *TEST_ONLY, env=cluster.env())
    print(f"quick study through SLURM: {res.wall_seconds:.0f} s")
    assert res.returncode == 0, (res.stdout + res.stderr)[-6000:] + "\n" + slurm_local.logs(cluster)
    return work


@pytest.fixture(scope="module")
def local_run(tmp_path_factory):
    work = copy_project(tmp_path_factory.mktemp("local"))
    res = run_snakemake(work, "--cores", "2", *CONFIG, timeout=1500)   # profiles/default, read by itself
    print(f"quick study locally: {res.wall_seconds:.0f} s")
    assert res.returncode == 0, (res.stdout + res.stderr)[-6000:]
    return work


def slurm_jobs(c):
    """SLURM job id -> rule, from the comment the executor gives each job (rule_<name>[_wildcards_...]),
    as squeue still lists finished jobs (MinJobAge)."""
    out = c.run("squeue", "--states=all", "--noheader", "--format=%i|%T|%k").stdout
    jobs = {}
    for line in out.splitlines():
        jobid, _state, comment = line.split("|", 2)
        m = re.match(r"rule_(.+?)(?:_wildcards_.*)?$", comment.strip())
        jobs[jobid.strip()] = m.group(1) if m else comment.strip()
    return jobs


def test_dem_runs_are_slurm_jobs_and_nothing_else(slurm_run, cluster):
    runs = pd.read_csv(slurm_run / "results_quick" / "dem" / "runs.csv")
    jobs = slurm_jobs(cluster)
    per_rule = pd.Series(list(jobs.values()), dtype=object).value_counts().to_dict()
    # each DEM run its own job; the light rules (designs, gathering, statistics, report) ran locally
    assert set(per_rule) == DEM_RULES, per_rule
    assert per_rule["simulate_point"] == len(runs), (per_rule, len(runs))
    assert per_rule["pack_pot"] == runs.seed.nunique(), per_rule
    # and sacct (from the job completion log) has every one of them, completed with exit code 0
    done = {r["JobID"]: r for r in slurm_local.completed_jobs(cluster)}
    assert set(done) == set(jobs), (sorted(set(done) ^ set(jobs)))
    bad = {j: (r["State"], r["ExitCode"]) for j, r in done.items() if (r["State"], r["ExitCode"]) != ("COMPLETED", "0:0")}
    assert not bad, bad
    assert len({r["JobName"] for r in done.values()}) == 1   # one workflow run (the executor's run id)


def test_tables_equal_a_local_run(slurm_run, local_run):
    """One thread per DEM job either way, on the same machine: bitwise the same (as a resumed run is,
    test_workflow_dem.py), so every table is compared byte for byte."""
    a, b = slurm_run / "results_quick" / "dem" / "tables", local_run / "results_quick" / "dem" / "tables"
    names = sorted(p.name for p in b.iterdir() if p.suffix in (".csv", ".json"))
    assert names and names == sorted(p.name for p in a.iterdir() if p.suffix in (".csv", ".json"))
    differ = [n for n in names if (a / n).read_bytes() != (b / n).read_bytes()]
    assert not differ, differ
    ra = pd.read_csv(slurm_run / "results_quick" / "dem" / "runs.csv").set_index("run_id").sort_index()
    rb = pd.read_csv(local_run / "results_quick" / "dem" / "runs.csv").set_index("run_id").sort_index()
    assert list(ra.index) == list(rb.index)
    assert (ra.impact_force_N.to_numpy() == rb.impact_force_N.to_numpy()).all()
