#include "spinodal/select_path.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

#include "spinodal/kernel.hpp"
#include "spinodal/pair_select.hpp"

namespace spinodal {

namespace {

constexpr SelectPath kConcrete[kSelectPaths] = {SelectPath::scalar, SelectPath::avx2,
                                                SelectPath::avx512_compress_store,
                                                SelectPath::avx512_register};

// Synthetic rows like those of the passes: a buffer of 512 particles in a unit cube, the
// row's particle at its centre, kernels that keep about a quarter of the candidates (28 %
// of a pass's candidates interact at N = 32768, N_ngb = 250, docs/performance.md).
struct CalibrationRows {
  static constexpr std::size_t kSize = 512;
  std::vector<double> x, y, z, h2, m, r2_out, m_out;
  std::vector<std::uint32_t> sel, index_out;
  double hi2 = 0.0, R2 = 0.0;
  CalibrationRows() {
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const double h = std::cbrt(0.25 * 3.0 / (4.0 * kPi));
    for (std::size_t k = 0; k < kSize; ++k) {
      x.push_back(u(rng));
      y.push_back(u(rng));
      z.push_back(u(rng));
      const double hk = h * (0.8 + 0.2 * u(rng));
      h2.push_back(hk * hk);
      m.push_back(1.0);
    }
    hi2 = h * h;
    R2 = hi2;
    sel.resize(kSize + 8);
    r2_out.resize(kSize);
    m_out.resize(kSize);
    index_out.resize(kSize);
  }
};

// Nanoseconds per candidate of one pass over `rows` rows of both selections by `path`.
double time_path(SelectPath path, CalibrationRows& c, int rows) {
  const auto start = std::chrono::steady_clock::now();
  std::size_t kept = 0;
  for (int r = 0; r < rows; ++r) {
    const double shift = 1e-3 * r;  // a different row each time
    kept += select_pairs(path, 0.5 + shift, 0.5, 0.5, c.hi2, c.x.data(), c.y.data(), c.z.data(),
                         c.h2.data(), 0, CalibrationRows::kSize, c.sel.data());
    kept += select_near(path, 0.5, 0.5 + shift, 0.5, c.R2, c.x.data(), c.y.data(), c.z.data(),
                        c.m.data(), CalibrationRows::kSize, c.r2_out.data(), c.m_out.data(),
                        c.index_out.data());
  }
  const auto stop = std::chrono::steady_clock::now();
  volatile std::size_t sink = kept;  // keeps the work from being optimised away
  (void)sink;
  const double ns = std::chrono::duration<double, std::nano>(stop - start).count();
  return ns / (2.0 * rows * CalibrationRows::kSize);
}

SelectCalibration calibrate() {
  SelectCalibration cal;
  cal.ns_per_candidate.fill(std::numeric_limits<double>::quiet_NaN());
  CalibrationRows rows;
  // Repeats interleaved across the paths, the best of each kept: a burst of other work on
  // the core then slows one repeat, not one path.
  constexpr int kRepeats = 7, kRows = 64;
  for (int repeat = 0; repeat < kRepeats; ++repeat) {
    for (SelectPath path : kConcrete) {
      if (!select_path_runs_here(path)) continue;
      const double t = time_path(path, rows, kRows);
      double& best = cal.ns_per_candidate[static_cast<int>(path)];
      if (std::isnan(best) || t < best) best = t;
    }
  }
  for (SelectPath path : kConcrete) {
    const double t = cal.ns_per_candidate[static_cast<int>(path)];
    if (!std::isnan(t) && t < cal.ns_per_candidate[static_cast<int>(cal.fastest)])
      cal.fastest = path;
  }
  return cal;
}

}  // namespace

const char* select_path_name(SelectPath path) {
  switch (path) {
    case SelectPath::automatic:
      return "auto";
    case SelectPath::scalar:
      return "scalar";
    case SelectPath::avx2:
      return "avx2";
    case SelectPath::avx512_compress_store:
      return "avx512-compress-store";
    case SelectPath::avx512_register:
      return "avx512-register";
  }
  return "?";
}

SelectPath select_path_from_name(const std::string& name) {
  if (name == "auto") return SelectPath::automatic;
  for (SelectPath path : kConcrete)
    if (name == select_path_name(path)) return path;
  throw std::invalid_argument("select_path: '" + name +
                              "' is none of auto, scalar, avx2, avx512-compress-store, "
                              "avx512-register");
}

bool select_path_runs_here(SelectPath path) {
  switch (path) {
    case SelectPath::scalar:
      return true;
#ifdef SPINODAL_X86_PATHS
    case SelectPath::avx2:
      return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    case SelectPath::avx512_compress_store:
    case SelectPath::avx512_register:
      return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
             __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#endif
    default:
      return false;
  }
}

const SelectCalibration& select_calibration() {
  static const SelectCalibration cal = calibrate();
  return cal;
}

SelectPath resolve_select_path(SelectPath requested) {
  if (requested == SelectPath::automatic) return select_calibration().fastest;
  if (!select_path_runs_here(requested))
    throw std::invalid_argument(std::string("select_path: '") + select_path_name(requested) +
                                "' does not run on this CPU or is not in this build");
  return requested;
}

}  // namespace spinodal
