#!/usr/bin/env bash
# Builds SWIFT with the peers' recipe, the one the engine's speed target is stated
# against: minimal SPH, Wendland C4 kernel, no MPI, interprocedural optimisation, code for
# the host's CPU, and --disable-hand-vec, without which SWIFT refuses to compile this
# kernel (below). Nothing else is set: every other option keeps SWIFT's default, so the
# binary is what a SWIFT user gets from that configure line.
#
#   benchmarks/peers/build_swift.sh SRC_DIR BUILD_DIR
#
# SRC_DIR is a SWIFT checkout (github.com/SWIFTSIM/SWIFT), BUILD_DIR a directory outside
# this repository (configure runs there, SRC_DIR is not written). The last line printed is
# the path of the binary (BUILD_DIR/swift). Needs autoconf, automake, libtool, a C
# compiler and HDF5 (Debian: apt-get install autoconf automake libtool libhdf5-dev;
# GSL and FFTW are optional for SWIFT and not needed for hydrodynamics).
set -euo pipefail
if [ $# -ne 2 ]; then
  echo "usage: $0 SRC_DIR BUILD_DIR" >&2
  exit 2
fi
SRC="$(cd "$1" && pwd)"
BUILD="$(realpath -m "$2")"
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
case "$BUILD/" in
  "$ROOT"/*) echo "refusing: BUILD_DIR $BUILD is inside the repository $ROOT" >&2; exit 2 ;;
esac
if [ ! -f "$SRC/configure.ac" ] || [ ! -f "$SRC/swift.c" ]; then
  echo "refusing: $SRC is not a SWIFT source tree (no configure.ac and swift.c)" >&2
  exit 2
fi
missing=()
for tool in autoreconf automake libtoolize make cc; do
  command -v "$tool" >/dev/null 2>&1 || missing+=("$tool")
done
if ! command -v h5cc >/dev/null 2>&1 && ! pkg-config --exists hdf5 2>/dev/null; then
  missing+=("HDF5 (h5cc or pkg-config hdf5)")
fi
if [ ${#missing[@]} -gt 0 ]; then
  echo "refusing: missing ${missing[*]}" >&2
  echo "  Debian/Ubuntu: apt-get install autoconf automake libtool make gcc libhdf5-dev" >&2
  exit 2
fi
# configure and autoreconf write into the source tree: work on a copy of it, so that
# SRC_DIR stays a clean checkout and one source can feed several builds.
mkdir -p "$BUILD"
rsync -a --delete --exclude .git "$SRC"/ "$BUILD"/src-copy/
cd "$BUILD/src-copy"
if [ ! -x configure ]; then
  ./autogen.sh >"$BUILD/autogen.log" 2>&1 || { cat "$BUILD/autogen.log" >&2; exit 1; }
fi
# HDF5: Debian's serial HDF5 has no h5cc wrapper on PATH in every release; its pkg-config
# name then gives configure the compiler wrapper's directory.
hdf5=()
if ! command -v h5cc >/dev/null 2>&1; then
  for cand in /usr/bin/h5cc /usr/bin/h5pcc /usr/lib/x86_64-linux-gnu/hdf5/serial/bin/h5cc; do
    if [ -x "$cand" ]; then hdf5=(--with-hdf5="$cand"); break; fi
  done
fi
# --disable-hand-vec is SWIFT's own condition for this kernel: its hand-written AVX pair
# loops exist for the cubic spline only, and kernel_hydro.h stops the build with an
# #error for any other kernel unless they are disabled. The compiler still vectorises
# (SWIFT's --enable-vec stays on).
./configure --with-hydro=minimal --with-kernel=wendland-C4 --disable-mpi --enable-ipo \
  --with-gcc-arch=native --disable-hand-vec "${hdf5[@]}" >"$BUILD/configure.log" 2>&1 ||
  { tail -40 "$BUILD/configure.log" >&2; echo "configure failed ($BUILD/configure.log)" >&2; exit 1; }
make -j "${JOBS:-2}" >"$BUILD/make.log" 2>&1 ||
  { tail -40 "$BUILD/make.log" >&2; echo "make failed ($BUILD/make.log)" >&2; exit 1; }
if head -c 4 swift | grep -q ELF; then cp swift "$BUILD/swift"; else ln -sf "$BUILD/src-copy/swift" "$BUILD/swift"; fi
grep -E '^ *(Compiler|CFLAGS|Hydro scheme|Kernel function|MPI enabled|HDF5 enabled)' \
  "$BUILD/configure.log" >&2 || true
echo "$BUILD/swift"
