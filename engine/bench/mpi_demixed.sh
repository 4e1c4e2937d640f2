#!/usr/bin/env bash
# Two ranks against one rank with one and with two threads, on the demixed state at the
# paper's resolution (engine/bench/mpi_scaling.md), alternated REPS times (default 2).
# One JSON line per run, each prefixed with its label.
set -euo pipefail
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
B="--n 100000 --ngb 250 --lattice --state demixed --steps 10"
for _ in $(seq "${REPS:-2}"); do
  echo "ranks2_threads1: $(spinodal bench $B --threads 1 --ranks 2 2>/dev/null)"
  echo "ranks1_threads1: $(spinodal bench $B --threads 1 2>/dev/null)"
  echo "ranks1_threads2: $(spinodal bench $B --threads 2 2>/dev/null)"
done
