// Selecting the pairs that interact before the pair physics runs on them.
//
// The pair-symmetric loops (pair_pass.hpp) pair particle i of a cell with every
// particle after it in the cell's buffer. Most of these candidates lie beyond both kernels:
// at N = 8192, N_ngb = 64, 83 % in the glass and 88 % in a demixed state
// (`spinodal bench pairs`; benchmarks/README.md). The physics costs
// as much on a candidate out of range as on a real pair, since the loops are branch-free.
// select_pairs therefore computes r^2 over the whole row first (a short vectorised loop)
// and packs the places k of the candidates within max(h_i, h_k) to the front of `sel`; the
// physics then runs over `sel` only. select_near does the same for the density pass's
// Newton solve, which needs the candidates within a radius with their r^2 and masses.
//
// The selection keeps every pair whose kernel terms can be non-zero (a margin of 1e-12
// in r^2 covers the rounding of q = r / h), so the sums are those of the whole row up to
// the order in which the vector lanes add them.
//
// Each function comes in several forms (select_path.hpp: scalar here, the x86 vector forms
// in pair_select_x86.hpp), chosen per call by `path`; a pass chooses once, so the branch
// is the same for every row. Every form computes r^2 with the same fused operations and
// compares it in the same way, so all of them keep the same places in the same order, to
// the bit. (A build without FMA, -march below x86-64-v3, computes the scalar form's r^2
// unfused: it may then differ from the vector forms in the last bit.)
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>

#include "spinodal/select_path.hpp"

namespace spinodal {

// Widening of max(h_i, h_k)^2 so that rounding never drops a pair with q < 1.
inline constexpr double kSelectMargin = 1.0 + 1e-12;

// r^2 as every form computes it: dz^2 + (dy^2 + dx^2), fused where the build has FMA
// (the vector forms always fuse; without FMA hardware only the scalar form runs).
inline double select_r2(double dx, double dy, double dz) {
#ifdef __FP_FAST_FMA
  return std::fma(dz, dz, std::fma(dy, dy, dx * dx));
#else
  return dz * dz + (dy * dy + dx * dx);
#endif
}

// The places k in [begin, end) of the buffered particles (bx, by, bz, squared smoothing
// lengths bh2) within max(h_i, h_k) of particle i at (xi, yi, zi) with hi2 = h_i^2,
// written in order to sel[0..count). Returns count. `sel` must have room for
// end - begin + 8 entries (whole vectors are stored).
inline std::size_t select_pairs_scalar(double xi, double yi, double zi, double hi2,
                                       const double* bx, const double* by, const double* bz,
                                       const double* bh2, std::size_t begin, std::size_t end,
                                       std::uint32_t* sel) {
  const double hi2m = hi2 * kSelectMargin;
  std::size_t kept = 0;
  for (std::size_t k = begin; k < end; ++k) {  // branch-free: every place is written
    const double r2 = select_r2(xi - bx[k], yi - by[k], zi - bz[k]);
    const double hk2m = bh2[k] * kSelectMargin;
    sel[kept] = static_cast<std::uint32_t>(k);
    kept += r2 < (hi2m > hk2m ? hi2m : hk2m) ? 1 : 0;
  }
  return kept;
}

// The buffered particles k in [0, n) with r^2 < R2 from (xi, yi, zi): their r^2, masses
// bm[k] and places k, in order, in out_r2, out_m and out_index[0..count). Returns count.
// The outputs must have room for n entries.
inline std::size_t select_near_scalar(double xi, double yi, double zi, double R2, const double* bx,
                                      const double* by, const double* bz, const double* bm,
                                      std::size_t n, double* out_r2, double* out_m,
                                      std::uint32_t* out_index) {
  std::size_t kept = 0;
  for (std::size_t k = 0; k < n; ++k) {  // branch-free: every entry is written
    const double r2 = select_r2(xi - bx[k], yi - by[k], zi - bz[k]);
    out_r2[kept] = r2;
    out_m[kept] = bm[k];
    out_index[kept] = static_cast<std::uint32_t>(k);
    kept += r2 < R2 ? 1 : 0;
  }
  return kept;
}

}  // namespace spinodal

#include "spinodal/pair_select_x86.hpp"

namespace spinodal {

// select_pairs_scalar's result, by the form `path` (a concrete path that runs here).
inline std::size_t select_pairs(SelectPath path, double xi, double yi, double zi, double hi2,
                                const double* bx, const double* by, const double* bz,
                                const double* bh2, std::size_t begin, std::size_t end,
                                std::uint32_t* sel) {
  switch (path) {
#ifdef SPINODAL_X86_PATHS
    case SelectPath::avx2:
      return select_pairs_avx2(xi, yi, zi, hi2, bx, by, bz, bh2, begin, end, sel);
    case SelectPath::avx512_compress_store:
      return select_pairs_avx512<true>(xi, yi, zi, hi2, bx, by, bz, bh2, begin, end, sel);
    case SelectPath::avx512_register:
      return select_pairs_avx512<false>(xi, yi, zi, hi2, bx, by, bz, bh2, begin, end, sel);
#endif
    default:
      return select_pairs_scalar(xi, yi, zi, hi2, bx, by, bz, bh2, begin, end, sel);
  }
}

// select_near_scalar's result, by the form `path` (a concrete path that runs here).
inline std::size_t select_near(SelectPath path, double xi, double yi, double zi, double R2,
                               const double* bx, const double* by, const double* bz,
                               const double* bm, std::size_t n, double* out_r2, double* out_m,
                               std::uint32_t* out_index) {
  switch (path) {
#ifdef SPINODAL_X86_PATHS
    case SelectPath::avx2:
      return select_near_avx2(xi, yi, zi, R2, bx, by, bz, bm, n, out_r2, out_m, out_index);
    case SelectPath::avx512_compress_store:
      return select_near_avx512<true>(xi, yi, zi, R2, bx, by, bz, bm, n, out_r2, out_m, out_index);
    case SelectPath::avx512_register:
      return select_near_avx512<false>(xi, yi, zi, R2, bx, by, bz, bm, n, out_r2, out_m, out_index);
#endif
    default:
      return select_near_scalar(xi, yi, zi, R2, bx, by, bz, bm, n, out_r2, out_m, out_index);
  }
}

}  // namespace spinodal
