# Workflow profile for a SLURM cluster (Snakemake's SLURM executor plugin, pinned: pip install -e '.[slurm]').
# Run from the clone's folder, on a login node (the head process is light and stays there):
#   snakemake --workflow-profile profiles/slurm
#   snakemake --workflow-profile profiles/slurm --configfile config/quick.yaml     # a smoke test first
# Several config files go after ONE --configfile (--configfile a.yaml b.yaml); a second --configfile
# replaces the first.  It replaces profiles/default (not read along with it).
#
# Each DEM run (rules pack_pot, simulate_point) is one SLURM job, sized by what its rule declares:
# threads -> --cpus-per-task, mem_mb -> --mem, runtime (minutes) -> --time.  Every other rule (designs,
# gathering, statistics, figures, report) is a `localrules:` entry of the Snakefile and runs here, in
# the head process, on at most `local-cores` cores.  The compute nodes must see this folder and the
# virtual environment at the same paths (a shared file system), as on most clusters.
executor: slurm
jobs: 100                      # DEM jobs queued or running at once; lower it if your cluster caps jobs per user
local-cores: 2                 # cores of the login node for the light local rules
rerun-incomplete: true         # a job killed mid-run (time limit, preemption, node failure) is rerun
latency-wait: 60               # seconds to wait for a job's outputs to appear on a shared file system
# locks stay on (unlike profiles/default): two heads on one results_dir would corrupt it.  After the head
# process itself was killed, run `snakemake --workflow-profile profiles/slurm --unlock` once.

default-resources:
  # What you change for your cluster; leave a line commented out where your cluster does not need it
  # (without slurm_partition the cluster's default partition is used, without slurm_account none is
  # passed, so a cluster without accounts works as is):
  # slurm_partition: "<partition>"     # sinfo lists them; the default one is marked *
  # slurm_account: "<account>"         # sacctmgr show associations user=$USER, or your project code
  runtime: 30                          # minutes; the fallback for a rule that declares no runtime
  # mem_mb: Snakemake's default, unless the rule declares it (the DEM rules do)

# Designs larger than the paper's (more spheres, a smaller time step) need more time per DEM run than
# the rules declare: raise it here (minutes), and pick a partition for the DEM jobs alone if you like:
# set-resources:
#   simulate_point:
#     runtime: 120
#     slurm_partition: "<short partition>"
#   pack_pot:
#     runtime: 60

# Executor settings (snakemake --help, "slurm" section), as command-line options without "--":
# slurm-logdir: logs/slurm      # SLURM's own job logs; default .snakemake/slurm_logs, kept only for failed jobs
# slurm-status-command: squeue  # a cluster without slurmdbd accounting (plain sacct fails) and MinJobAge >= 120 s
