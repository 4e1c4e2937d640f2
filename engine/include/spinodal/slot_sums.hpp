// Sums in an order that does not depend on the number of threads.
//
// The pair-symmetric passes (pair_pass.hpp) and the conduction sweep (conduction.cpp)
// give every pair to both of its particles, so a particle's sum collects terms from many
// cells. Floating-point addition is not associative: were the terms grouped by thread,
// the last bits of every sum, and so of the whole run, would change with the number of
// threads. The work is split instead into a fixed number S of slots (Params::sum_slots):
// slot s takes the chunks of kSlotChunk consecutive cells s, s + S, s + 2S, ... in order,
// whichever thread runs it, into sum arrays of its own, and the slots' arrays are added in
// slot order at the end. A result then depends on S, never on the threads or the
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

}  // namespace spinodal
