#!/usr/bin/env bash
# Scaling with N (N_ngb = 250): the glass and the demixed state, 1 thread, two rounds;
# one JSON line per run (engine/bench/README.md, "Scaling with N on this host"):
#   engine/bench/scaling.sh > scaling.jsonl
cd "$(dirname "$0")/../.." && source .venv/bin/activate
export OPENBLAS_NUM_THREADS=1
for round in 1 2; do
  for state in glass demixed; do
    spinodal bench --n 4096 --ngb 250 --threads 1 --steps 20 --state $state
    spinodal bench --n 32768 --ngb 250 --threads 1 --steps 10 --state $state
    spinodal bench --n 262144 --ngb 250 --threads 1 --steps 5 --tile 2 --state $state
    spinodal bench --n 884736 --ngb 250 --threads 1 --steps 3 --tile 3 --state $state
  done
done
