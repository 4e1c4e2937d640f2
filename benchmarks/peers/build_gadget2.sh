#!/usr/bin/env bash
# Builds Gadget-2.0.7 for the peers' comparison: SPH only (NOGRAVITY) in a periodic box
# (PERIODIC), with the options the distributed Makefile switches on otherwise kept
# (PEANOHILBERT, WALLCLOCK, SYNCHRONIZATION, UNEQUALSOFTENINGS) except the two that need
# what hydrodynamics does not: the PM grid (PMGRID, FFTW 2) and HDF5 output. Float
# precision (the default), -O3 -march=native as the other codes of the comparison.
#
#   benchmarks/peers/build_gadget2.sh SRC_DIR BUILD_DIR
#
# SRC_DIR holds Gadget-2.0.7's Gadget2/ directory (its Makefile as distributed, here
# Makefile.original where a copy has edited Makefile) or is that directory; BUILD_DIR is
# outside this repository. The last line printed is the binary's path. Needs an MPI C
# compiler (mpicc) and GSL (Debian: apt-get install libopenmpi-dev libgsl-dev).
set -euo pipefail
if [ $# -ne 2 ]; then
  echo "usage: $0 SRC_DIR BUILD_DIR" >&2
  exit 2
fi
SRC="$(cd "$1" && pwd)"
[ -d "$SRC/Gadget2" ] && SRC="$SRC/Gadget2"
BUILD="$(realpath -m "$2")"
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
case "$BUILD/" in
  "$ROOT"/*) echo "refusing: BUILD_DIR $BUILD is inside the repository $ROOT" >&2; exit 2 ;;
esac
if [ ! -f "$SRC/hydra.c" ] || [ ! -f "$SRC/density.c" ]; then
  echo "refusing: $SRC is not Gadget-2's source directory (no hydra.c, density.c)" >&2
  exit 2
fi
MPICC="${MPICC:-mpicc}"
missing=()
command -v make >/dev/null 2>&1 || missing+=(make)
command -v "$MPICC" >/dev/null 2>&1 || missing+=("$MPICC (an MPI C compiler)")
if ! printf '#include <gsl/gsl_rng.h>\nint main(void){return 0;}\n' |
  cc -x c - -o /dev/null -lgsl -lgslcblas -lm 2>/dev/null; then
  missing+=("GSL (gsl/gsl_rng.h, -lgsl)")
fi
if [ ${#missing[@]} -gt 0 ]; then
  echo "refusing: missing ${missing[*]}" >&2
  echo "  Debian/Ubuntu: apt-get install make libopenmpi-dev openmpi-bin libgsl-dev" >&2
  exit 2
fi
mkdir -p "$BUILD"
rsync -a --delete --exclude html --exclude '*.o' "$SRC"/ "$BUILD"/src-copy/
cd "$BUILD/src-copy"
MAKEFILE=Makefile
[ -f Makefile.original ] && MAKEFILE=Makefile.original
OPT="-DPERIODIC -DNOGRAVITY -DUNEQUALSOFTENINGS -DPEANOHILBERT -DWALLCLOCK -DSYNCHRONIZATION"
# The Makefile's own variables are replaced on the command line: no site paths, no FFTW
# (used only with PMGRID) and no HDF5.
make -f "$MAKEFILE" -j "${JOBS:-2}" CC="$MPICC" OPTIMIZE="-O3 -march=native -Wall" \
  OPT="$OPT" SYSTYPE=none GSL_INCL= GSL_LIBS= FFTW_INCL= FFTW_LIBS= FFTW_LIB= \
  HDF5INCL= HDF5LIB= MPICHLIB= >"$BUILD/make.log" 2>&1 ||
  { tail -30 "$BUILD/make.log" >&2; echo "make failed ($BUILD/make.log)" >&2; exit 1; }
cp Gadget2 "$BUILD/Gadget2"
echo "[build_gadget2] $("$MPICC" --version | head -1); OPT = $OPT" >&2
echo "$BUILD/Gadget2"
