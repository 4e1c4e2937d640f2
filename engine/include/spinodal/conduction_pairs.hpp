// The conduction coefficients of every interacting pair, stored for the RKL2 stages
// (conduction.hpp). The force pass records them as it visits pairs (forces.cpp), so the
// super-steps cost no neighbour search and no kernel evaluation of their own.
//
// Every pair once (i < j in the pair loops' sense), as rows: particle i and the j it
// pairs with, each with
//   c_ij = (kappa_i + kappa_j) Fbar_ij / (rho_i rho_j)  (<= 0),
// so that du_i/dt += m_j c_ij (T_i - T_j) and du_j/dt += m_i c_ij (T_j - T_i) (eq. 9 as
// pair_physics.hpp's conduction_term). c is stored in single precision: it is a fixed
// coefficient (relative error 6e-8, far below the SPH operator's percent-level error),
// the temperatures and sums stay double, and the same c serves both sides of a pair, so
// sum m u is conserved to double round-off. One list per slot of the force pass (its
// cells, in order: slot_sums.hpp), so that recording and sweeping need no atomics and
// the sweep sums in the same order for any number of threads.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "spinodal/pair_physics.hpp"

#if defined(__AVX512F__) && defined(__AVX512VL__)
#include <immintrin.h>
#endif

namespace spinodal {

// c_ij above: pair_physics.hpp's conduction_term for unit masses and a unit temperature
// difference.
inline double conduction_coefficient(double inv_rho_i, double inv_rho_j, double kappa_i,
                                     double kappa_j, double F_bar) {
  return conduction_term(1.0, inv_rho_i, inv_rho_j, kappa_i, kappa_j, 1.0, 0.0, F_bar);
}

struct ConductionPairs {
  struct List {
    std::vector<std::uint32_t> row_i, row_end;  // row r: particle row_i[r], pairs to row_end[r]
    std::vector<std::uint32_t> j;
    std::vector<float> c;
    std::size_t size = 0;  // pairs in use (j and c are grown, never shrunk)
    void clear() {
      row_i.clear();
      row_end.clear();
      size = 0;
    }
  };
  std::vector<List> lists;
  // True when a kernel spans more than half the box: a row may then hold the same j twice
  // (two periodic images), and the sweep must not scatter in vector lanes.
  bool repeats = false;

  std::size_t pair_count() const {
    std::size_t total = 0;
    for (const List& l : lists) total += l.size;
    return total;
  }
  std::size_t memory_bytes() const {
    std::size_t bytes = 0;
    for (const List& l : lists)
      bytes += (l.row_i.capacity() + l.row_end.capacity() + l.j.capacity()) * 4 +
               l.c.capacity() * sizeof(float);
    return bytes;
  }

  // Appends particle i's row from `count` candidates: coefficient c[k] (0 beyond the
  // support) and index j[k]. Only the non-zero ones are kept.
  static void append_row(List& l, std::uint32_t i, const double* c, const std::uint32_t* j,
                         std::size_t count) {
    if (l.j.size() < l.size + count + 8) {
      // Geometric growth by 1.25 (not 2): the lists hold most of the engine's memory
      // (about 125 pairs per particle at N_ngb = 250, 8 bytes each).
      const std::size_t grown = (l.size + count) + (l.size + count) / 4 + 1024;
      l.j.resize(grown);
      l.c.resize(grown);
    }
    std::uint32_t* out_j = l.j.data() + l.size;
    float* out_c = l.c.data() + l.size;
    std::size_t kept = 0, k = 0;
#if defined(__AVX512F__) && defined(__AVX512VL__)
    // Most candidates lie beyond the support (c = 0): compress the rest, 8 at a time.
    const __m512d zero = _mm512_setzero_pd();
    for (; k + 8 <= count; k += 8) {
      const __m512d cv = _mm512_loadu_pd(c + k);
      const __mmask8 keep = _mm512_cmp_pd_mask(cv, zero, _CMP_NEQ_OQ);
      if (!keep) continue;
      // Compressed into registers and stored whole (room: 8 past l.size + count): the
      // compress store to memory can be slow microcode on some CPUs (select_path.hpp).
      _mm256_storeu_ps(out_c + kept,
                       _mm256_maskz_compress_ps(keep, _mm512_maskz_cvtpd_ps(0xFF, cv)));
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(out_j + kept),
                          _mm256_maskz_compress_epi32(
                              keep, _mm256_loadu_si256(reinterpret_cast<const __m256i*>(j + k))));
      kept += static_cast<std::size_t>(__builtin_popcount(keep));
    }
#endif
    for (; k < count; ++k) {  // branch-free
      out_c[kept] = static_cast<float>(c[k]);
      out_j[kept] = j[k];
      kept += c[k] != 0.0 ? 1 : 0;
    }
    if (kept == 0) return;
    l.size += kept;
    l.row_i.push_back(i);
    l.row_end.push_back(static_cast<std::uint32_t>(l.size));
  }
};

}  // namespace spinodal
