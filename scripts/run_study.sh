#!/usr/bin/env bash
# The main job: the default study (snakemake --cores 2 on config/config.yaml), after
# installing what it needs (scripts/bootstrap.sh). Extra arguments go to snakemake.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck source=scripts/bootstrap.sh
source "$ROOT/scripts/bootstrap.sh"
cd "$ROOT"
snakemake --cores 2 "$@"
# The study graded against the paper (spinodal.paper.fidelity), when the run made it.
if [ "$#" -eq 0 ] && [ -f results/tables/fidelity.md ]; then
  cat results/tables/fidelity.md
fi
