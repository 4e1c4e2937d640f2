# SLURM profile of the local test cluster (scripts/slurm_cluster.sh: one node of this
# machine's 2 CPUs, partition `debug`, account `spinodal`; docs/cluster.md):
#   sudo ./scripts/slurm_cluster.sh start && export SLURM_CONF=/tmp/spinodal-slurm/etc/slurm.conf
#   snakemake --workflow-profile workflow/profiles/slurm-local --configfile STUDY.yaml
# Every glass and run is a SLURM job; the light rules (configs, reduce) run locally.
# MPI runs (study config `mpi: {ranks: 2, launcher: srun --mpi=pmix}`) are started by
# srun inside their job: Debian's Slurm PMIx plugin (PMIx 4) serves the PMIx 5 client of
# the PyPI Open MPI 5 wheel, so its ranks are Slurm tasks (signalled at the time limit and
# by scancel, accounted by sacct). `mpirun` inside the job works too (Open MPI reads the
# allocation), but its ranks are children of mpirun, not tasks of the step.
executor: slurm
jobs: 4
local-cores: 1
latency-wait: 5
retries: 0
rerun-incomplete: true
printshellcmds: true
show-failed-logs: true
# The plugin's first status query after a submission (its default, 40 s, suits a big
# cluster's scheduler, not a job of a few seconds).
slurm-init-seconds-before-status-checks: 2
# Job states from squeue, not sacct: sacct reports a scancelled job as "CANCELLED by
# <uid>", which snakemake-executor-plugin-slurm 2.8.0 does not take for a failure, so
# Snakemake would wait for it forever; squeue says "CANCELLED" (and keeps finished jobs
# for MinJobAge, 300 s here, beyond the plugin's longest pause between queries, 180 s).
slurm-status-command: squeue

default-resources:
  slurm_account: spinodal
  slurm_partition: debug
  runtime: 10            # minutes
  mem_mb: 1000

set-threads:
  glass: 1
  run: 1
