#!/usr/bin/env bash
# Runs once in the new conda environment, from the directory snakemake was started in
# (the repository root, or set SPINODAL_SOURCE to it).
set -euo pipefail
SRC="${SPINODAL_SOURCE:-$PWD}"
python -m pip install -r "$SRC/environment.txt"
# Editable, as scripts/bootstrap.sh installs it: the jobs run the checkout's Python code
# (an edited module takes effect at once); the engine is built in a directory of its own.
python -m pip install --no-build-isolation --no-deps --editable "$SRC" \
  --config-settings=build-dir="$SRC/build/conda-{wheel_tag}"
