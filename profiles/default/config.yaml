# Workflow profile: Snakemake reads it by itself (profiles/default beside the Snakefile).
# Resumability after a hard kill (SIGKILL, power loss): rerunning the same command finishes the study.
rerun-incomplete: true   # a job killed mid-run is rerun; its partial outputs are removed first
nolock: true             # a killed run leaves a stale lock behind; so do not start two runs on one results_dir at once
