#!/usr/bin/env bash
# Every test: C++ unit tests (ctest), Python physics, run, workflow tests (pytest) and the
# style checks. Installs what it needs first (scripts/bootstrap.sh).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck source=scripts/bootstrap.sh
source "$ROOT/scripts/bootstrap.sh"
cd "$ROOT"

echo "[tests] style: ruff, clang-format" >&2
ruff check python tests workflow
ruff format --check python tests workflow
# Every C++ source and header, the subfolders (engine/include/spinodal/mpi, engine/src/mpi)
# included.
mapfile -t cxx < <(find engine python/src tests/cpp -type f \( -name '*.cpp' -o -name '*.hpp' \) | sort)
clang-format --dry-run -Werror "${cxx[@]}"

echo "[tests] C++ unit tests" >&2
cmake -S . -B build/ctest -G Ninja -DSPINODAL_TESTS=ON -DSPINODAL_PYTHON=OFF \
  -DPython_EXECUTABLE="$(command -v python)" >/dev/null
cmake --build build/ctest
ctest --test-dir build/ctest --output-on-failure

echo "[tests] Python tests" >&2
# Two workers (pytest-xdist), each test module on one of them (its module fixtures made
# once): the SLURM tests mostly wait for the cluster while the other worker goes on;
# tests/python/conftest.py orders the modules, the slowest first.
# The two workers' engines run up to 2 OpenMP threads each on the same cores: threads that
# spin while they wait would take the cores from the other worker, so they sleep instead.
export OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-passive}"
python -m pytest -q -p no:cacheprovider -n 2 --dist loadfile --no-loadscope-reorder tests/python "$@"
