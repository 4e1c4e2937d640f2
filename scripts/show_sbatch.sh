#!/usr/bin/env bash
# The sbatch line the SLURM profile submits for one run of config/paper.yaml, on a machine
# without SLURM (docs/mpi.md): Snakemake runs with the profile in a scratch directory
# whose PATH holds an `sbatch` that refuses (and the account and partition queries the
# executor plugin makes first), so the plugin prints the sbatch call it made and nothing
# runs. The run's glass is a placeholder file there, so that the run itself, not its
# glass, is the job submitted.
#   ./scripts/show_sbatch.sh [RUN_TARGET]
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$ROOT/.venv/bin/activate"
TARGET="${1:-results/runs/L~1/N~100000/ngb~250/dt~0.0005/sigma~glass/seed~1/T0~0.8/thermostat~none/tau~inf/run.nc}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/bin" "$work/results/glass/L~1/N~100000/ngb~250/seed~1"
touch "$work/results/glass/L~1/N~100000/ngb~250/seed~1/glass.nc"
cat >"$work/bin/sbatch" <<'SH'
#!/bin/sh
echo "sbatch: no SLURM on this machine: nothing submitted" >&2
exit 1
SH
printf '#!/bin/sh\necho myaccount\n' >"$work/bin/sacctmgr"
for tool in squeue sacct sinfo scontrol; do printf '#!/bin/sh\nexit 1\n' >"$work/bin/$tool"; done
chmod +x "$work/bin/"*
PATH="$work/bin:$PATH" snakemake "$TARGET" --snakefile "$ROOT/workflow/Snakefile" \
  --directory "$work" --workflow-profile "$ROOT/workflow/profiles/slurm" \
  --configfile "$ROOT/config/paper.yaml" --retries 0 --slurm-init-seconds-before-status-checks 1 \
  --default-resources "slurm_account='myaccount'" "slurm_partition='compute'" runtime=30 mem_mb=2000 \
  >"$work/snakemake.log" 2>&1 || true
# The sbatch call (the plugin's error message quotes it), without the long --wrap tail.
grep -A1 "sbatch call:" "$work/snakemake.log" | tail -1 | sed -e 's/^ *//' -e 's/ --wrap=.*/ --wrap="python -m snakemake ... (the rule run inside the job)"/'
# What the job then runs: the rule's shell command.
grep -m1 "^Shell command: srun\|^Shell command: mpirun" "$work/snakemake.log" || true
