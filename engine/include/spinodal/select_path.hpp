// Which code packs the near candidates of a row on this CPU (pair_select.hpp).
//
// The selection is the one place where the engine's speed depends on how a CPU executes a
// particular instruction rather than on its vector width: AVX-512 packs the kept lanes with
// a compress, which some CPUs execute fast into a register but as slow microcode when the
// destination is memory, and AVX2 has no compress at all (a table of permutations stands
// in). So the form is chosen by measurement, once per process: every form that this build
// carries and this CPU executes is timed on the same synthetic rows, and the fastest is
// taken (select_calibration; about a millisecond). Every form keeps the same pairs in the
// same order (test_pair_select, test_select_paths), so the choice never changes a result.
#pragma once

#include <array>
#include <string>

namespace spinodal {

enum class SelectPath : int {
  automatic = -1,             // the fastest measured here (select_calibration)
  scalar = 0,                 // plain C++, any CPU
  avx2 = 1,                   // 4 lanes, left-packing by a permutation table
  avx512_compress_store = 2,  // 8 lanes, vpcompress to memory
  avx512_register = 3,        // 8 lanes, vpcompress into a register, then a plain store
};
inline constexpr int kSelectPaths = 4;  // the concrete paths, scalar .. avx512_register

// "auto", "scalar", "avx2", "avx512-compress-store", "avx512-register".
const char* select_path_name(SelectPath path);
// The path of a name above; std::invalid_argument naming the choices otherwise.
SelectPath select_path_from_name(const std::string& name);
// Whether this build carries the path and this CPU (and its operating system) executes it.
bool select_path_runs_here(SelectPath path);

struct SelectCalibration {
  SelectPath fastest = SelectPath::scalar;
  // Nanoseconds per candidate of each concrete path (index = its value), the best of
  // several repeats; NaN where the path does not run here.
  std::array<double, kSelectPaths> ns_per_candidate{};
};

// Measured at the first call (thread-safe), then the same for the rest of the process.
const SelectCalibration& select_calibration();

// `automatic` -> the calibration's fastest; a concrete path -> itself if it runs here,
// otherwise std::invalid_argument (before any work is done with it).
SelectPath resolve_select_path(SelectPath requested);

}  // namespace spinodal
