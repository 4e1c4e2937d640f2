// Selecting the pairs that interact before the pair physics runs on them.
//
// The pair-symmetric loops (pair_pass.hpp) pair particle i of a cell with every
// particle after it in the cell's buffer. Most of these candidates lie beyond both kernels:
// at N = 8192, N_ngb = 64, 83 % in the glass and 88 % in a demixed state
// (`spinodal bench pairs`; benchmarks/README.md). The physics costs
// as much on a candidate out of range as on a real pair, since the loops are branch-free.
// select_pairs therefore computes r^2 over the whole row first (a short vectorised loop)
// and packs the places k of the candidates within max(h_i, h_k) to the front of `sel`; the
// physics then runs over `sel` only.
//
// The selection keeps every pair whose kernel terms can be non-zero (a margin of 1e-12
// in r^2 covers the rounding of q = r / h), so the sums are those of the whole row up to
// the order in which the vector lanes add them.
#pragma once

#include <cstddef>
#include <cstdint>

#if (defined(__AVX512F__) && defined(__AVX512VL__)) || defined(__AVX2__)
#include <immintrin.h>
#endif

namespace spinodal {

#if !(defined(__AVX512F__) && defined(__AVX512VL__)) && defined(__AVX2__)
// AVX2 has no compress store. For each 4-bit mask of kept lanes, the permutation that
// packs those lanes to the front: as 32-bit halves of 4 doubles (for vpermps over 8
// floats) and as 4 32-bit lanes (for indices).
struct LeftPack {
  alignas(32) std::int32_t doubles[16][8];
  alignas(16) std::int32_t ints[16][4];
};
constexpr LeftPack make_left_pack() {
  LeftPack t{};
  for (int mask = 0; mask < 16; ++mask) {
    int kept = 0;
    for (int lane = 0; lane < 4; ++lane) {
      if (!(mask & (1 << lane))) continue;
      t.doubles[mask][2 * kept] = 2 * lane;
      t.doubles[mask][2 * kept + 1] = 2 * lane + 1;
      t.ints[mask][kept] = lane;
      ++kept;
    }
  }
  return t;
}
inline constexpr LeftPack kLeftPack = make_left_pack();
#endif

// Widening of max(h_i, h_k)^2 so that rounding never drops a pair with q < 1.
inline constexpr double kSelectMargin = 1.0 + 1e-12;

// The places k in [begin, end) of the buffered particles (bx, by, bz, squared smoothing
// lengths bh2) within max(h_i, h_k) of particle i at (xi, yi, zi) with hi2 = h_i^2,
// written in order to sel[0..count). Returns count. `sel` must have room for
// end - begin + 8 entries (whole vectors are stored).
inline std::size_t select_pairs(double xi, double yi, double zi, double hi2, const double* bx,
                                const double* by, const double* bz, const double* bh2,
                                std::size_t begin, std::size_t end, std::uint32_t* sel) {
  std::size_t kept = 0, k = begin;
  const double hi2m = hi2 * kSelectMargin;
#if defined(__AVX512F__) && defined(__AVX512VL__)
  const __m512d vx = _mm512_set1_pd(xi), vy = _mm512_set1_pd(yi), vz = _mm512_set1_pd(zi);
  const __m512d vhi2 = _mm512_set1_pd(hi2m), margin = _mm512_set1_pd(kSelectMargin);
  __m256i lane = _mm256_add_epi32(_mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7),
                                  _mm256_set1_epi32(static_cast<int>(begin)));
  const __m256i eight = _mm256_set1_epi32(8);
  for (; k + 8 <= end; k += 8) {
    const __m512d dx = _mm512_sub_pd(vx, _mm512_loadu_pd(bx + k));
    const __m512d dy = _mm512_sub_pd(vy, _mm512_loadu_pd(by + k));
    const __m512d dz = _mm512_sub_pd(vz, _mm512_loadu_pd(bz + k));
    const __m512d r2 = _mm512_fmadd_pd(dz, dz, _mm512_fmadd_pd(dy, dy, _mm512_mul_pd(dx, dx)));
    const __m512d reach2 = _mm512_max_pd(vhi2, _mm512_mul_pd(_mm512_loadu_pd(bh2 + k), margin));
    const __mmask8 keep = _mm512_cmp_pd_mask(r2, reach2, _CMP_LT_OQ);
    _mm256_mask_compressstoreu_epi32(sel + kept, keep, lane);
    lane = _mm256_add_epi32(lane, eight);
    kept += static_cast<std::size_t>(__builtin_popcount(keep));
  }
#elif defined(__AVX2__)
  const __m256d vx = _mm256_set1_pd(xi), vy = _mm256_set1_pd(yi), vz = _mm256_set1_pd(zi);
  const __m256d vhi2 = _mm256_set1_pd(hi2m), margin = _mm256_set1_pd(kSelectMargin);
  __m128i lane = _mm_add_epi32(_mm_setr_epi32(0, 1, 2, 3), _mm_set1_epi32(static_cast<int>(begin)));
  const __m128i four = _mm_set1_epi32(4);
  for (; k + 4 <= end; k += 4) {
    const __m256d dx = _mm256_sub_pd(vx, _mm256_loadu_pd(bx + k));
    const __m256d dy = _mm256_sub_pd(vy, _mm256_loadu_pd(by + k));
    const __m256d dz = _mm256_sub_pd(vz, _mm256_loadu_pd(bz + k));
    const __m256d r2 = _mm256_fmadd_pd(dz, dz, _mm256_fmadd_pd(dy, dy, _mm256_mul_pd(dx, dx)));
    const __m256d reach2 = _mm256_max_pd(vhi2, _mm256_mul_pd(_mm256_loadu_pd(bh2 + k), margin));
    const int keep = _mm256_movemask_pd(_mm256_cmp_pd(r2, reach2, _CMP_LT_OQ));
    const __m128i perm = _mm_load_si128(reinterpret_cast<const __m128i*>(kLeftPack.ints[keep]));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(sel + kept),
                     _mm_castps_si128(_mm_permutevar_ps(_mm_castsi128_ps(lane), perm)));
    lane = _mm_add_epi32(lane, four);
    kept += static_cast<std::size_t>(__builtin_popcount(static_cast<unsigned>(keep)));
  }
#endif
  for (; k < end; ++k) {  // branch-free: every place is written, only the near ones kept
    const double dx = xi - bx[k], dy = yi - by[k], dz = zi - bz[k];
    const double r2 = dx * dx + dy * dy + dz * dz;
    const double reach2 = hi2m > bh2[k] * kSelectMargin ? hi2m : bh2[k] * kSelectMargin;
    sel[kept] = static_cast<std::uint32_t>(k);
    kept += r2 < reach2 ? 1 : 0;
  }
  return kept;
}

}  // namespace spinodal
