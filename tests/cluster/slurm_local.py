"""A throw-away single-node SLURM cluster on this host, for tests/test_slurm.py (and by hand).

Debian's slurm-wlm (22.05 on Debian 12) and munge, installed with apt-get if missing; every file the
cluster uses (slurm.conf, cgroup.conf, munge key and socket, state, spool, logs, the job completion
log) lives in one folder, so nothing under /etc is read or written and a system SLURM or munge, if
any, is left alone. The daemons (munged, slurmctld, slurmd) run in the foreground as children of this
process, on free ports, and `stop` ends exactly those (after cancelling the cluster's own jobs).

    sudo python tests/cluster/slurm_local.py up /tmp/slurm-test    # prints: export SLURM_CONF=... PATH=...
    export SLURM_CONF=/tmp/slurm-test/slurm.conf PATH=/tmp/slurm-test/bin:$PATH
    sbatch --wrap hostname; squeue --states=all; sacct --completion
    sudo python tests/cluster/slurm_local.py down /tmp/slurm-test

Accounting: SLURM 22.05 has no accounting_storage/filetxt any more (only none, slurmdbd, mysql), and a
slurmdbd needs a MySQL/MariaDB server.  Without one, plain `sacct` answers "Slurm accounting storage
is disabled" (exit 1), but JobCompType=jobcomp/filetxt writes one line per finished job, which
`sacct --completion` (`-c`) reads (see completed_jobs).  Snakemake's SLURM executor polls job states with plain `sacct` by
default, which fails here, so the cluster keeps finished jobs in slurmctld's memory for an hour
(MinJobAge=3600) and the executor is told to poll with `squeue` (--slurm-status-command squeue).

bin/srun, first on PATH: inside a job, Snakemake's slurm-jobstep executor (0.6.1) starts the rule with
srun in an environment without SLURM_* variables, SLURM_CONF among them, so the real srun would not
find this cluster's slurm.conf; the shim hands it back (see write_config).

Not a model for a production cluster: no cgroups (ProctrackType=proctrack/linuxproc, TaskPlugin=task/none,
so no memory or CPU containment beyond the scheduler's bookkeeping), SlurmUser=root, one partition.
"""
from __future__ import annotations

import argparse
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

TOOLS = ("munged", "slurmctld", "slurmd", "sbatch", "srun", "sinfo", "squeue", "scancel", "sacct", "scontrol")
SBIN = ("/usr/sbin", "/sbin")
PARTITION = "debug"
CLUSTER_NAME = "potcal"


def which(tool):
    """A tool on PATH or in /usr/sbin (root's daemons are not on every PATH)."""
    return shutil.which(tool) or shutil.which(tool, path=os.pathsep.join(SBIN))


def missing_tools():
    return [t for t in TOOLS if which(t) is None]


def can_install():
    """Why this host cannot install the packages, or None."""
    if os.name != "posix" or os.geteuid() != 0:
        return "needs root (apt-get install, daemons running as SlurmUser=root)"
    if shutil.which("apt-get") is None:
        return "needs apt-get (Debian/Ubuntu) to install slurm-wlm and munge"
    return None


def install(log=print):
    """apt-get install slurm-wlm munge, only if one of the tools is missing."""
    missing = missing_tools()
    if not missing:
        return
    why = can_install()
    if why:
        raise RuntimeError(f"missing {missing}; cannot install them: {why}")
    log(f"installing slurm-wlm and munge (missing: {', '.join(missing)})")
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    subprocess.run(["apt-get", "update", "-qq"], check=True, env=env)
    subprocess.run(["apt-get", "install", "-y", "-qq", "slurm-wlm", "munge"], check=True, env=env)
    still = missing_tools()
    if still:
        raise RuntimeError(f"apt-get install slurm-wlm munge left these missing: {still}")


def free_port():
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def detect_node():
    """This host as slurmd sees it (`slurmd -C`): name, CPU topology and memory; falls back to
    os.cpu_count() and /proc/meminfo."""
    name = socket.gethostname().split(".")[0]
    try:
        out = subprocess.run([which("slurmd"), "-C"], capture_output=True, text=True, timeout=30).stdout
        line = next(l for l in out.splitlines() if l.startswith("NodeName="))
        fields = dict(kv.split("=", 1) for kv in line.split())
    except (StopIteration, OSError, subprocess.SubprocessError, TypeError, ValueError):
        mem_kb = int(re.search(r"MemTotal:\s+(\d+)", Path("/proc/meminfo").read_text()).group(1))
        fields = {"NodeName": name, "CPUs": str(os.cpu_count() or 1), "RealMemory": str(mem_kb // 1024)}
    fields.pop("UpTime", None)
    # leave the host some memory: a node whose RealMemory exceeds what slurmd finds is drained
    fields["RealMemory"] = str(max(256, int(int(fields["RealMemory"]) * 0.9)))
    return fields


@dataclass
class Cluster:
    root: Path
    node: dict = field(default_factory=dict)
    ctld_port: int = 0
    slurmd_port: int = 0
    procs: dict = field(default_factory=dict)   # name -> Popen, the daemons this process started

    @property
    def conf(self):
        return self.root / "slurm.conf"

    @property
    def jobcomp(self):
        return self.root / "jobcomp.log"

    @property
    def munge_socket(self):
        return self.root / "munge" / "munge.socket"

    @property
    def nodename(self):
        return self.node["NodeName"]

    @property
    def bin(self):
        return self.root / "bin"

    def env(self, base=None):
        """The environment for SLURM's client commands (sbatch, sinfo, sacct ...) against this cluster:
        SLURM_CONF, and bin/ first on PATH (its srun finds this cluster inside a job, see write_config)."""
        base = dict(os.environ if base is None else base)
        path = os.pathsep.join([str(self.bin), base.get("PATH", os.defpath)])
        return dict(base, SLURM_CONF=str(self.conf), PATH=path)

    def run(self, *cmd, check=True, timeout=60):
        return subprocess.run([which(cmd[0]) or cmd[0], *cmd[1:]], env=self.env(), capture_output=True,
                              text=True, check=check, timeout=timeout)


def write_config(root) -> Cluster:
    """slurm.conf and cgroup.conf for this host in root (created), with free ports and private paths."""
    root = Path(root).resolve()
    root.mkdir(parents=True, exist_ok=True)
    os.chmod(root, 0o755)   # munged refuses a socket in a world-writable folder; jobs need to read it
    c = Cluster(root=root, node=detect_node(), ctld_port=free_port(), slurmd_port=free_port())
    for d in ("state", "spool", "munge", "logs"):
        (root / d).mkdir(exist_ok=True)
    os.chmod(root / "munge", 0o755)
    host = c.nodename
    node_line = " ".join(f"{k}={v}" for k, v in c.node.items())
    c.conf.write_text(f"""\
# generated by tests/cluster/slurm_local.py: a single-node cluster on {host}
ClusterName={CLUSTER_NAME}
SlurmctldHost={host}(127.0.0.1)
SlurmctldPort={c.ctld_port}
SlurmdPort={c.slurmd_port}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket={c.munge_socket}
StateSaveLocation={root}/state
SlurmdSpoolDir={root}/spool
SlurmctldPidFile={root}/slurmctld.pid
SlurmdPidFile={root}/slurmd.pid
SlurmctldLogFile={root}/logs/slurmctld.log
SlurmdLogFile={root}/logs/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
# no cgroups: track job processes through /proc, no task containment
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
MpiDefault=none
SwitchType=switch/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
ReturnToService=2
MailProg=/bin/true
# a job that asks for no memory gets this much per CPU, not the whole node
DefMemPerCPU=1000
SlurmdTimeout=300
InactiveLimit=0
KillWait=10
# no slurmdbd: accounting_storage/filetxt is gone in 22.05; `sacct --completion` reads JobCompLoc
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc={c.jobcomp}
# finished jobs stay visible to squeue for an hour (what Snakemake's executor polls without sacct)
MinJobAge=3600
{node_line} NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName={PARTITION} Nodes={host} Default=YES MaxTime=INFINITE State=UP
""")
    # read by slurmd where a cgroup plugin gets loaded; none is used (see ProctrackType/TaskPlugin)
    (root / "cgroup.conf").write_text("# generated by tests/cluster/slurm_local.py: cgroups are not used\n"
                                      "CgroupPlugin=autodetect\nIgnoreSystemd=yes\n")
    (root / "plugstack.conf").write_text("")   # not /etc/slurm's
    with open(c.conf, "a") as f:
        f.write(f"PlugStackConfig={root}/plugstack.conf\n")
    # Inside a job, Snakemake's slurm-jobstep executor (0.6.1) runs the rule with `srun`, in an environment
    # stripped of SLURM_* variables, SLURM_CONF among them: srun would look for /etc/slurm/slurm.conf
    # (none, or another cluster's). Jobs inherit PATH (sbatch --export=ALL), so this srun, first on the
    # PATH that env() gives, points the real one at this cluster. A cluster configured in /etc/slurm or
    # configless needs nothing of the sort.
    c.bin.mkdir(exist_ok=True)
    shim = c.bin / "srun"
    shim.write_text(f"#!/bin/sh\nSLURM_CONF={c.conf} exec {which('srun')} \"$@\"\n")
    shim.chmod(0o755)
    return c


def _daemon(c: Cluster, name, cmd):
    log = open(c.root / "logs" / f"{name}.out", "ab")
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                            env=c.env(), start_new_session=True)
    c.procs[name] = proc
    return proc


def _wait(what, predicate, timeout, c: Cluster):
    deadline = time.time() + timeout
    while time.time() < deadline:
        for name, p in c.procs.items():
            if p.poll() is not None:
                raise RuntimeError(f"{name} exited ({p.returncode}) while waiting for {what}:\n{logs(c)}")
        if predicate():
            return
        time.sleep(0.5)
    raise RuntimeError(f"timed out after {timeout} s waiting for {what}:\n{logs(c)}")


def logs(c: Cluster, tail=40):
    out = []
    for f in sorted((c.root / "logs").glob("*")):
        lines = f.read_text(errors="replace").splitlines()[-tail:]
        out.append(f"--- {f.name}\n" + "\n".join(lines))
    return "\n".join(out)


def node_state(c: Cluster):
    r = c.run("sinfo", "-h", "-N", "-o", "%T", check=False, timeout=20)
    return r.stdout.strip() if r.returncode == 0 else ""


def start(c: Cluster, timeout=120):
    """munged, slurmctld, slurmd; returns once sinfo shows the node idle. Stops what it started on failure."""
    try:
        key = c.root / "munge" / "munge.key"
        if not key.exists():
            key.write_bytes(os.urandom(1024))
        os.chmod(key, 0o400)
        _daemon(c, "munged", [which("munged"), "--foreground", "--force", f"--socket={c.munge_socket}",
                              f"--key-file={key}", f"--pid-file={c.root}/munge/munged.pid",
                              f"--seed-file={c.root}/munge/munged.seed",
                              f"--log-file={c.root}/logs/munged.log"])
        _wait("the munge socket", c.munge_socket.exists, 30, c)
        _daemon(c, "slurmctld", [which("slurmctld"), "-D", "-i", "-f", str(c.conf)])
        _wait("slurmctld", lambda: c.run("scontrol", "ping", check=False, timeout=20).stdout.count("UP") > 0,
              timeout, c)
        _daemon(c, "slurmd", [which("slurmd"), "-D", "-f", str(c.conf), "-N", c.nodename])
        _wait(f"node {c.nodename} idle", lambda: node_state(c) == "idle", timeout, c)
    except BaseException:
        stop(c)
        raise
    return c


def stop(c: Cluster, timeout=30):
    """Cancel the cluster's jobs, then end the daemons this process started (slurmd, slurmctld, munged)."""
    if "slurmctld" in c.procs and c.procs["slurmctld"].poll() is None:
        try:
            ids = c.run("squeue", "-h", "-o", "%i", check=False, timeout=20).stdout.split()
            if ids:
                c.run("scancel", *ids, check=False, timeout=20)
                deadline = time.time() + timeout
                while time.time() < deadline and c.run("squeue", "-h", "-t", "PD,R,CG", "-o", "%i",
                                                       check=False, timeout=20).stdout.strip():
                    time.sleep(1)
        except (OSError, subprocess.SubprocessError):
            pass
    for name in ("slurmd", "slurmctld", "munged"):
        p = c.procs.pop(name, None)
        if p is None or p.poll() is not None:
            continue
        p.send_signal(signal.SIGTERM)
        try:
            p.wait(timeout)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait(10)


def up(root, log=print) -> Cluster:
    """Install if missing, write the configuration, start the daemons: a cluster ready for sbatch."""
    install(log)
    return start(write_config(root))


def completed_jobs(c: Cluster):
    """Finished jobs as `sacct --completion` reports them (from the job completion log): a list of
    dicts with JobID, JobName, State, ExitCode."""
    r = c.run("sacct", "--completion", "--allusers", "--parsable2", "--noheader",
              "--format=JobID,JobName%256,State,ExitCode", check=False)
    if r.returncode != 0:
        raise RuntimeError(f"sacct --completion failed: {r.stderr.strip()}")
    rows = []
    for line in r.stdout.splitlines():
        parts = line.split("|")
        if len(parts) >= 4:
            rows.append(dict(JobID=parts[0], JobName=parts[1], State=parts[2], ExitCode=parts[3]))
    return rows


def jobcomp_records(c: Cluster):
    """The job completion log itself, one dict per job (JobId, Name, JobState, WorkDir, ...)."""
    if not c.jobcomp.exists():
        return []
    rows = []
    for line in c.jobcomp.read_text().splitlines():
        rows.append(dict(re.findall(r"(\w+)=(\S*)", line)))
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("action", choices=("up", "down", "conf"))
    ap.add_argument("root", type=Path, help="folder for the cluster's files (created)")
    a = ap.parse_args(argv)
    if a.action == "conf":
        print(write_config(a.root).conf.read_text())
        return 0
    if a.action == "up":
        c = up(a.root)
        # hand the daemons over: they keep running after this command (down ends them by pid)
        (a.root / "daemons.pid").write_text("".join(f"{n} {p.pid}\n" for n, p in c.procs.items()))
        print(f"export SLURM_CONF={c.conf} PATH={c.bin}:$PATH")
        return 0
    # down: the daemons `up` started, by the pids it recorded
    pids = a.root / "daemons.pid"
    if not pids.exists():
        print("no daemons.pid: nothing started there", file=sys.stderr)
        return 1
    env = dict(os.environ, SLURM_CONF=str(a.root / "slurm.conf"))
    ids = subprocess.run([which("squeue"), "-h", "-o", "%i"], env=env, capture_output=True, text=True).stdout.split()
    if ids:
        subprocess.run([which("scancel"), *ids], env=env)
        time.sleep(3)
    for line in pids.read_text().splitlines()[::-1]:   # slurmd, slurmctld, then munged
        name, pid = line.split()
        try:
            os.kill(int(pid), signal.SIGTERM)
        except ProcessLookupError:
            pass
    pids.unlink()
    return 0


if __name__ == "__main__":
    sys.exit(main())
