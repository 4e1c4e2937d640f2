// Per-thread sums of the pair-symmetric passes (pair_pass.hpp): every pair
// adds to both of its particles, so each OpenMP thread adds into arrays of its own and
// the passes sum them at the end. Thread 0 adds straight into the result arrays; the
// others into blocks of one scratch vector, sized once per pass inside the parallel
// region (call thread_sum_arrays from every thread, after an `omp single` sized it).
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

namespace spinodal {

// The k-th of `count` sum arrays of thread t (n values, zeroed): own[k] for thread 0,
// else block (t - 1) of `scratch`, which must hold count * n * (threads - 1) values.
inline double* thread_sum_array(double* const* own, std::vector<double>& scratch, std::size_t n,
                                int count, int k, int t) {
  double* a = t == 0 ? own[k] : scratch.data() + (static_cast<std::size_t>(t - 1) * count + k) * n;
  std::fill(a, a + n, 0.0);
  return a;
}

// Scratch for `count` arrays of n values for every thread after the first.
inline void size_thread_sums(std::vector<double>& scratch, std::size_t n, int count, int threads) {
  scratch.resize(static_cast<std::size_t>(count) * n * static_cast<std::size_t>(threads - 1));
}

// The k-th array of thread u >= 1 (for the final sum over threads).
inline const double* thread_sum_block(const std::vector<double>& scratch, std::size_t n, int count,
                                      int k, int u) {
  return scratch.data() + (static_cast<std::size_t>(u - 1) * count + k) * n;
}

}  // namespace spinodal
