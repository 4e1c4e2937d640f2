#!/usr/bin/env bash
# What the machine's cores give independent work: the one-rank, one-thread benchmark of the
# demixed state alone, then two copies at once (no communication, nothing shared),
# alternated REPS times (default 2). If two copies each run as fast as one alone, a
# parallel run's shortfall from 2x is the code's, not the machine's.
set -euo pipefail
B="--n 100000 --ngb 250 --lattice --state demixed --steps 10 --threads 1"
tmp="$(mktemp -d)"
for _ in $(seq "${REPS:-2}"); do
  echo "alone: $(spinodal bench $B 2>/dev/null)"
  spinodal bench $B >"$tmp/a.json" 2>/dev/null &
  spinodal bench $B >"$tmp/b.json" 2>/dev/null
  wait
  echo "pair_a: $(cat "$tmp/a.json")"
  echo "pair_b: $(cat "$tmp/b.json")"
done
rm -rf "$tmp"
