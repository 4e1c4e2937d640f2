// Sums in an order that does not depend on the number of threads.
//
// The pair-symmetric passes (pair_pass.hpp) and the conduction sweep (conduction.cpp)
// give every pair to both of its particles, so a particle's sum collects terms from many
// cells. Floating-point addition is not associative: were the terms grouped by thread,
// the last bits of every sum, and so of the whole run, would change with the number of
// threads. The work is split instead into a fixed number S of slots (Params::sum_slots):
// slot s takes the chunks of kSlotChunk consecutive cells s, s + S, s + 2S, ... in order,
// whichever thread runs it, into sum arrays of its own, and the slots' arrays are added in
// slot order at the end (fold_slot_sums). A result then depends on S, never on the threads or the
// schedule; a pass keeps at most S threads busy. Slot 0 adds straight into the result
// arrays, slot s > 0 into block s - 1 of a scratch vector (sized once per pass, on one
// thread, before any slot starts).
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

namespace spinodal {

// Cells per chunk: consecutive cells share most of their neighbours (cache), and chunks
// dealt round-robin to the slots give every slot about the same share of dense and
// dilute regions.
constexpr int kSlotChunk = 4;

// The k-th of `count` sum arrays of slot s (n values, zeroed): own[k] for slot 0, else
// block (s - 1) of `scratch`, which must hold count * n * (slots - 1) values.
inline double* slot_sum_array(double* const* own, std::vector<double>& scratch, std::size_t n,
                              int count, int k, int s) {
  double* a = s == 0 ? own[k] : scratch.data() + (static_cast<std::size_t>(s - 1) * count + k) * n;
  std::fill(a, a + n, 0.0);
  return a;
}

// Scratch for `count` arrays of n values for every slot after the first.
inline void size_slot_sums(std::vector<double>& scratch, std::size_t n, int count, int slots) {
  scratch.resize(static_cast<std::size_t>(count) * n * static_cast<std::size_t>(slots - 1));
}

// The k-th array of slot s >= 1 (for the final sum over the slots, in slot order).
inline const double* slot_sum_block(const std::vector<double>& scratch, std::size_t n, int count,
                                    int k, int s) {
  return scratch.data() + (static_cast<std::size_t>(s - 1) * count + k) * n;
}

// Slots 1 .. slots - 1 added into the result arrays own[0 .. count), in slot order for
// every particle: the first `added` arrays are sums, the others maxima. Called by every
// thread of a parallel region after the slots are done. One vector loop per slot and
// array, without a barrier between them: loops of the same n with a static schedule give
// every thread the same particles, so each particle still takes the slots in order. The
// caller needs a barrier before reading other threads' particles.
inline void fold_slot_sums(double* const* own, const std::vector<double>& scratch, std::size_t n,
                           int count, int added, int slots) {
  for (int k = 0; k < count; ++k) {
    double* out = own[k];
    for (int s = 1; s < slots; ++s) {
      const double* a = slot_sum_block(scratch, n, count, k, s);
      if (k < added) {
#pragma omp for simd schedule(static) nowait
        for (std::size_t i = 0; i < n; ++i) out[i] += a[i];
      } else {
#pragma omp for simd schedule(static) nowait
        for (std::size_t i = 0; i < n; ++i) out[i] = std::max(out[i], a[i]);
      }
    }
  }
}

}  // namespace spinodal
