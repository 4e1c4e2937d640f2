// The x86 vector forms of the pair selection (pair_select.hpp; the choice among them:
// select_path.hpp). Each carries its own instruction set as a target attribute, so every
// build on x86 has all of them whatever its -march, and runs only those the CPU executes.
//
// AVX2 has no compress: the kept lanes of four are packed left by a permutation from a
// table indexed by the 4-bit mask. AVX-512 packs eight with vpcompress, either straight to
// memory or into a register that is then stored whole; which is faster depends on the CPU.
// Every form stores whole vectors: the callers give `sel` end - begin + 8 entries of room
// and the outputs of select_near n entries (what lies past the kept count is scratch).
#pragma once

#if defined(__x86_64__) || defined(__i386__)
#define SPINODAL_X86_PATHS 1

#include <immintrin.h>

#include <cstddef>
#include <cstdint>

#define SPINODAL_TARGET_AVX2 __attribute__((target("avx2,fma")))
#define SPINODAL_TARGET_AVX512 __attribute__((target("avx512f,avx512vl,avx2,fma")))

namespace spinodal {

// For each 4-bit mask of kept lanes, the permutation that packs those lanes to the front:
// as 32-bit halves of 4 doubles (for vpermps over 8 floats) and as 4 32-bit lanes (for
// indices).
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

// select_r2 fused, for the scalar tails of the vector forms (they always have FMA).
SPINODAL_TARGET_AVX2 inline double fused_r2(double dx, double dy, double dz) {
  return __builtin_fma(dz, dz, __builtin_fma(dy, dy, dx * dx));
}

SPINODAL_TARGET_AVX2 inline __m256d fused_r2(__m256d dx, __m256d dy, __m256d dz) {
  return _mm256_fmadd_pd(dz, dz, _mm256_fmadd_pd(dy, dy, _mm256_mul_pd(dx, dx)));
}

SPINODAL_TARGET_AVX512 inline __m512d fused_r2(__m512d dx, __m512d dy, __m512d dz) {
  return _mm512_fmadd_pd(dz, dz, _mm512_fmadd_pd(dy, dy, _mm512_mul_pd(dx, dx)));
}

SPINODAL_TARGET_AVX2 inline std::size_t select_pairs_avx2(double xi, double yi, double zi,
                                                          double hi2, const double* bx,
                                                          const double* by, const double* bz,
                                                          const double* bh2, std::size_t begin,
                                                          std::size_t end, std::uint32_t* sel) {
  const double hi2m = hi2 * kSelectMargin;
  const __m256d vx = _mm256_set1_pd(xi), vy = _mm256_set1_pd(yi), vz = _mm256_set1_pd(zi);
  const __m256d vhi2 = _mm256_set1_pd(hi2m), margin = _mm256_set1_pd(kSelectMargin);
  __m128i lane = _mm_add_epi32(_mm_setr_epi32(0, 1, 2, 3), _mm_set1_epi32(static_cast<int>(begin)));
  const __m128i four = _mm_set1_epi32(4);
  std::size_t kept = 0, k = begin;
  for (; k + 4 <= end; k += 4) {
    const __m256d r2 = fused_r2(_mm256_sub_pd(vx, _mm256_loadu_pd(bx + k)),
                                _mm256_sub_pd(vy, _mm256_loadu_pd(by + k)),
                                _mm256_sub_pd(vz, _mm256_loadu_pd(bz + k)));
    const __m256d reach2 = _mm256_max_pd(vhi2, _mm256_mul_pd(_mm256_loadu_pd(bh2 + k), margin));
    const int keep = _mm256_movemask_pd(_mm256_cmp_pd(r2, reach2, _CMP_LT_OQ));
    const __m128i perm = _mm_load_si128(reinterpret_cast<const __m128i*>(kLeftPack.ints[keep]));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(sel + kept),
                     _mm_castps_si128(_mm_permutevar_ps(_mm_castsi128_ps(lane), perm)));
    lane = _mm_add_epi32(lane, four);
    kept += static_cast<std::size_t>(__builtin_popcount(static_cast<unsigned>(keep)));
  }
  for (; k < end; ++k) {
    const double r2 = fused_r2(xi - bx[k], yi - by[k], zi - bz[k]);
    const double hk2m = bh2[k] * kSelectMargin;
    sel[kept] = static_cast<std::uint32_t>(k);
    kept += r2 < (hi2m > hk2m ? hi2m : hk2m) ? 1 : 0;
  }
  return kept;
}

template <bool kCompressStore>
SPINODAL_TARGET_AVX512 inline std::size_t select_pairs_avx512(double xi, double yi, double zi,
                                                              double hi2, const double* bx,
                                                              const double* by, const double* bz,
                                                              const double* bh2, std::size_t begin,
                                                              std::size_t end, std::uint32_t* sel) {
  const double hi2m = hi2 * kSelectMargin;
  const __m512d vx = _mm512_set1_pd(xi), vy = _mm512_set1_pd(yi), vz = _mm512_set1_pd(zi);
  const __m512d vhi2 = _mm512_set1_pd(hi2m), margin = _mm512_set1_pd(kSelectMargin);
  __m256i lane = _mm256_add_epi32(_mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7),
                                  _mm256_set1_epi32(static_cast<int>(begin)));
  const __m256i eight = _mm256_set1_epi32(8);
  std::size_t kept = 0, k = begin;
  for (; k + 8 <= end; k += 8) {
    const __m512d r2 = fused_r2(_mm512_sub_pd(vx, _mm512_loadu_pd(bx + k)),
                                _mm512_sub_pd(vy, _mm512_loadu_pd(by + k)),
                                _mm512_sub_pd(vz, _mm512_loadu_pd(bz + k)));
    // max(hi2, hk2) in the masked form: GCC 12 warns on the unmasked one's undefined source.
    const __m512d reach2 =
        _mm512_mask_max_pd(vhi2, 0xFF, vhi2, _mm512_mul_pd(_mm512_loadu_pd(bh2 + k), margin));
    const __mmask8 keep = _mm512_cmp_pd_mask(r2, reach2, _CMP_LT_OQ);
    if constexpr (kCompressStore) {
      _mm256_mask_compressstoreu_epi32(sel + kept, keep, lane);
    } else {
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(sel + kept),
                          _mm256_maskz_compress_epi32(keep, lane));
    }
    lane = _mm256_add_epi32(lane, eight);
    kept += static_cast<std::size_t>(__builtin_popcount(keep));
  }
  for (; k < end; ++k) {
    const double r2 = fused_r2(xi - bx[k], yi - by[k], zi - bz[k]);
    const double hk2m = bh2[k] * kSelectMargin;
    sel[kept] = static_cast<std::uint32_t>(k);
    kept += r2 < (hi2m > hk2m ? hi2m : hk2m) ? 1 : 0;
  }
  return kept;
}

SPINODAL_TARGET_AVX2 inline std::size_t select_near_avx2(double xi, double yi, double zi, double R2,
                                                         const double* bx, const double* by,
                                                         const double* bz, const double* bm,
                                                         std::size_t n, double* out_r2,
                                                         double* out_m, std::uint32_t* out_index) {
  const __m256d vx = _mm256_set1_pd(xi), vy = _mm256_set1_pd(yi), vz = _mm256_set1_pd(zi);
  const __m256d vR2 = _mm256_set1_pd(R2);
  __m128i lane = _mm_setr_epi32(0, 1, 2, 3);
  const __m128i four = _mm_set1_epi32(4);
  std::size_t kept = 0, k = 0;
  for (; k + 4 <= n; k += 4) {  // kept <= k: the whole-vector stores stay inside n
    const __m256d r2 = fused_r2(_mm256_sub_pd(vx, _mm256_loadu_pd(bx + k)),
                                _mm256_sub_pd(vy, _mm256_loadu_pd(by + k)),
                                _mm256_sub_pd(vz, _mm256_loadu_pd(bz + k)));
    const int keep = _mm256_movemask_pd(_mm256_cmp_pd(r2, vR2, _CMP_LT_OQ));
    const __m256i perm =
        _mm256_load_si256(reinterpret_cast<const __m256i*>(kLeftPack.doubles[keep]));
    const __m128i perm_int = _mm_load_si128(reinterpret_cast<const __m128i*>(kLeftPack.ints[keep]));
    _mm256_storeu_pd(out_r2 + kept,
                     _mm256_castps_pd(_mm256_permutevar8x32_ps(_mm256_castpd_ps(r2), perm)));
    _mm256_storeu_pd(out_m + kept, _mm256_castps_pd(_mm256_permutevar8x32_ps(
                                       _mm256_castpd_ps(_mm256_loadu_pd(bm + k)), perm)));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out_index + kept),
                     _mm_castps_si128(_mm_permutevar_ps(_mm_castsi128_ps(lane), perm_int)));
    lane = _mm_add_epi32(lane, four);
    kept += static_cast<std::size_t>(__builtin_popcount(static_cast<unsigned>(keep)));
  }
  for (; k < n; ++k) {
    const double r2 = fused_r2(xi - bx[k], yi - by[k], zi - bz[k]);
    out_r2[kept] = r2;
    out_m[kept] = bm[k];
    out_index[kept] = static_cast<std::uint32_t>(k);
    kept += r2 < R2 ? 1 : 0;
  }
  return kept;
}

template <bool kCompressStore>
SPINODAL_TARGET_AVX512 inline std::size_t select_near_avx512(double xi, double yi, double zi,
                                                             double R2, const double* bx,
                                                             const double* by, const double* bz,
                                                             const double* bm, std::size_t n,
                                                             double* out_r2, double* out_m,
                                                             std::uint32_t* out_index) {
  const __m512d vx = _mm512_set1_pd(xi), vy = _mm512_set1_pd(yi), vz = _mm512_set1_pd(zi);
  const __m512d vR2 = _mm512_set1_pd(R2);
  __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  const __m256i eight = _mm256_set1_epi32(8);
  std::size_t kept = 0, k = 0;
  for (; k + 8 <= n; k += 8) {  // kept <= k: the whole-vector stores stay inside n
    const __m512d r2 = fused_r2(_mm512_sub_pd(vx, _mm512_loadu_pd(bx + k)),
                                _mm512_sub_pd(vy, _mm512_loadu_pd(by + k)),
                                _mm512_sub_pd(vz, _mm512_loadu_pd(bz + k)));
    const __mmask8 keep = _mm512_cmp_pd_mask(r2, vR2, _CMP_LT_OQ);
    const __m512d m = _mm512_loadu_pd(bm + k);
    if constexpr (kCompressStore) {
      _mm512_mask_compressstoreu_pd(out_r2 + kept, keep, r2);
      _mm512_mask_compressstoreu_pd(out_m + kept, keep, m);
      _mm256_mask_compressstoreu_epi32(out_index + kept, keep, lane);
    } else {
      _mm512_storeu_pd(out_r2 + kept, _mm512_maskz_compress_pd(keep, r2));
      _mm512_storeu_pd(out_m + kept, _mm512_maskz_compress_pd(keep, m));
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(out_index + kept),
                          _mm256_maskz_compress_epi32(keep, lane));
    }
    lane = _mm256_add_epi32(lane, eight);
    kept += static_cast<std::size_t>(__builtin_popcount(keep));
  }
  for (; k < n; ++k) {
    const double r2 = fused_r2(xi - bx[k], yi - by[k], zi - bz[k]);
    out_r2[kept] = r2;
    out_m[kept] = bm[k];
    out_index[kept] = static_cast<std::uint32_t>(k);
    kept += r2 < R2 ? 1 : 0;
  }
  return kept;
}

}  // namespace spinodal

#endif
