# SLURM profile (snakemake-executor-plugin-slurm): the paper-scale study on a cluster,
#   snakemake --workflow-profile workflow/profiles/slurm --configfile config/paper.yaml
# (as the workflow profile, it replaces workflow/profiles/default and its cores: 2, which
# would otherwise cap the threads of every job at 2).
# Set the account and partition of your site below.
executor: slurm
jobs: 50                 # at most 50 jobs queued at once (40 runs + glass)
cores: 256               # only an upper bound of the threads of one job
local-cores: 2           # the light rules (configs, reduce, figures, tables) run locally
latency-wait: 60         # seconds to wait for files on a shared file system
retries: 1
rerun-incomplete: true
printshellcmds: true
show-failed-logs: true
# Job states from squeue, not sacct: sacct reports a scancelled job as "CANCELLED by
# <uid>", which snakemake-executor-plugin-slurm 2.8.0 does not take for a failure (Snakemake
# would wait for it forever). squeue needs the site's MinJobAge above 180 s (the plugin's
# longest pause between queries; SLURM's default is 300 s).
slurm-status-command: squeue

default-resources:
  # slurm_account: "myaccount"
  # slurm_partition: "compute"
  runtime: 30            # minutes
  mem_mb: 2000

# Threads per job (OpenMP); cpus_per_task follows the threads. A run is an MPI job when
# the study config sets mpi.ranks > 1 (config/paper.yaml: 4): --ntasks=ranks, each task
# --cpus-per-task=threads, started inside the job by mpi.launcher (srun --mpi=pmix: Slurm's
# PMIx plugin serves the Open MPI 5 of the PyPI wheel, each rank a task of the step;
# docs/cluster.md, checked on a local cluster by tests/python/test_slurm.py).
set-threads:
  glass: 16
  run: 16

set-resources:
  glass:
    runtime: 240
    mem_mb: 8000
  run:
    runtime: 2880        # 48 h: the paper's run took 15 h on 48 cores
    mem_mb: 8000
