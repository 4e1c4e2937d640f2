// pair_select.hpp's selections (the vectorised pre-passes of the pair loops), every form
// this CPU executes (select_path.hpp), against plain loops over the same buffer: the same
// places in the same order, for rows that start anywhere (not only at multiples of the
// vector width), the same r^2 to the bit, and nothing written past the room promised.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <vector>

#include "check.hpp"
#include "spinodal/pair_select.hpp"

using spinodal::SelectPath;

namespace {

struct Buffer {
  std::vector<double> x, y, z, h2, m;
};

Buffer random_buffer(std::size_t n, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Buffer b;
  for (std::size_t k = 0; k < n; ++k) {
    b.x.push_back(u(rng));
    b.y.push_back(u(rng));
    b.z.push_back(u(rng));
    const double h = 0.1 + 0.3 * u(rng);  // kernels from 0.1 to 0.4 wide
    b.h2.push_back(h * h);
    b.m.push_back(0.5 + u(rng));
  }
  return b;
}

void check_pairs(SelectPath path, const Buffer& b) {
  const std::size_t n = b.x.size();
  int rows = 0;
  for (std::size_t i = 0; i < n; i += 17) {
    for (std::size_t begin : {std::size_t{0}, i + 1, i + 2, i + 3, i + 6, n - 1, n}) {
      if (begin > n) continue;
      const double hi2 = b.h2[i];
      std::vector<std::uint32_t> want;
      for (std::size_t k = begin; k < n; ++k) {
        const double dx = b.x[i] - b.x[k], dy = b.y[i] - b.y[k], dz = b.z[i] - b.z[k];
        if (dx * dx + dy * dy + dz * dz < (hi2 > b.h2[k] ? hi2 : b.h2[k])) want.push_back(k);
      }
      const std::uint32_t guard = 0xDEADBEEF;
      std::vector<std::uint32_t> sel(n - begin + 8 + 4, guard);
      const std::size_t got =
          spinodal::select_pairs(path, b.x[i], b.y[i], b.z[i], hi2, b.x.data(), b.y.data(),
                                 b.z.data(), b.h2.data(), begin, n, sel.data());
      check::truth(got == want.size(), "as many pairs as the plain loop finds");
      bool same = got == want.size();
      for (std::size_t s = 0; same && s < got; ++s) same = sel[s] == want[s];
      check::truth(same, "the same places, in order");
      bool untouched = true;
      for (std::size_t s = n - begin + 8; s < sel.size(); ++s) untouched &= sel[s] == guard;
      check::truth(untouched, "nothing written beyond end - begin + 8 entries");
      ++rows;
    }
  }
  check::truth(rows > 50, "rows tested");
}

// The forms' r^2 agree to the bit where the build has FMA; without it the scalar form
// does not fuse (pair_select.hpp), and the two agree to rounding.
bool same_r2(double a, double b) {
#ifdef __FP_FAST_FMA
  return a == b;
#else
  return std::abs(a - b) <= 4e-16 * std::abs(b);
#endif
}

void check_near(SelectPath path, const Buffer& b) {
  const std::size_t n = b.x.size();
  for (std::size_t i = 0; i < n; i += 13) {
    for (std::size_t len : {n, n - 1, n - 3, std::size_t{5}, std::size_t{0}}) {
      const double R2 = b.h2[i];
      std::vector<double> r2_want(len), m_want(len), r2(len + 4, -1.0), m(len + 4, -1.0);
      std::vector<std::uint32_t> index_want(len), index(len + 4, 0xDEADBEEF);
      const std::size_t want = spinodal::select_near_scalar(
          b.x[i], b.y[i], b.z[i], R2, b.x.data(), b.y.data(), b.z.data(), b.m.data(), len,
          r2_want.data(), m_want.data(), index_want.data());
      const std::size_t got =
          spinodal::select_near(path, b.x[i], b.y[i], b.z[i], R2, b.x.data(), b.y.data(),
                                b.z.data(), b.m.data(), len, r2.data(), m.data(), index.data());
      check::truth(got == want, "as many near candidates as the scalar form");
      bool same = got == want;
      for (std::size_t s = 0; same && s < got; ++s)
        same = same_r2(r2[s], r2_want[s]) && m[s] == m_want[s] && index[s] == index_want[s];
      check::truth(same, "the same r^2 (bits where the build has FMA), masses and places");
      bool untouched = true;
      for (std::size_t s = len; s < len + 4; ++s) untouched &= index[s] == 0xDEADBEEF;
      check::truth(untouched, "nothing written beyond n entries");
      for (std::size_t k = 0; k < len; ++k) {  // the scalar form against a plain loop
        const double dx = b.x[i] - b.x[k], dy = b.y[i] - b.y[k], dz = b.z[i] - b.z[k];
        const double d2 = dx * dx + dy * dy + dz * dz;
        if (std::abs(d2 - R2) < 1e-9) continue;  // rounding may go either way here
        bool listed = false;
        for (std::size_t s = 0; s < want; ++s) listed |= index_want[s] == k;
        check::truth(listed == (d2 < R2), "the scalar form lists exactly those within R");
      }
    }
  }
}

// The margin: every pair whose kernel the pair loops evaluate as non-zero, q = r (1/h) < 1
// with r = sqrt(r^2) as they compute it, must be selected, also where rounding puts r^2 at
// or above h^2. Pairs at a few ulps around r = h, for many h; without the margin some of
// them are lost.
void check_margin(SelectPath path, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> uh(0.05, 0.5);
  int edge_pairs = 0, lost = 0, far_kept = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    const double h = uh(rng);
    double r = h;
    for (int ulp = 0; ulp < 3; ++ulp) r = std::nextafter(r, 0.0);
    for (int ulp = 0; ulp < 7; ++ulp, r = std::nextafter(r, 1.0)) {
      const double bx[1] = {r}, zero[1] = {0.0}, h2[1] = {0.0};
      std::uint32_t sel[16];
      const std::size_t kept =
          spinodal::select_pairs(path, 0.0, 0.0, 0.0, h * h, bx, zero, zero, h2, 0, 1, sel);
      const double q = std::sqrt(r * r) * (1.0 / h);
      if (q < 1.0) {
        ++edge_pairs;
        lost += kept == 1 ? 0 : 1;
      }
    }
    const double beyond[1] = {h * (1.0 + 1e-9)}, zero[1] = {0.0}, h2[1] = {0.0};
    std::uint32_t sel[16];
    far_kept += static_cast<int>(
        spinodal::select_pairs(path, 0.0, 0.0, 0.0, h * h, beyond, zero, zero, h2, 0, 1, sel));
  }
  check::truth(edge_pairs > 10000, "pairs at the kernel's edge tested");
  check::truth(lost == 0, "no pair with q < 1 dropped at the kernel's edge");
  check::truth(far_kept == 0, "pairs at r = h (1 + 1e-9) dropped");
}

}  // namespace

int main() {
  std::mt19937_64 rng(7);
  const Buffer b = random_buffer(203, rng);
  int tested = 0;
  for (int k = 0; k < spinodal::kSelectPaths; ++k) {
    const auto path = static_cast<SelectPath>(k);
    check::truth(spinodal::select_path_from_name(spinodal::select_path_name(path)) == path,
                 "a path's name gives it back");
    if (!spinodal::select_path_runs_here(path)) {
      std::printf("test_pair_select: %s does not run on this CPU: not tested here\n",
                  spinodal::select_path_name(path));
      bool refused = false;
      try {
        spinodal::resolve_select_path(path);
      } catch (const std::invalid_argument&) {
        refused = true;
      }
      check::truth(refused, "a path this CPU cannot run is refused");
      continue;
    }
    std::printf("test_pair_select: %s\n", spinodal::select_path_name(path));
    check_pairs(path, b);
    check_near(path, b);
    check_margin(path, rng);
    ++tested;
  }
  check::truth(tested >= 1, "at least the scalar form tested");
  const SelectPath fastest = spinodal::resolve_select_path(SelectPath::automatic);
  check::truth(spinodal::select_path_runs_here(fastest), "auto resolves to a path that runs here");
  bool bad_name = false;
  try {
    spinodal::select_path_from_name("avx1024");
  } catch (const std::invalid_argument&) {
    bad_name = true;
  }
  check::truth(bad_name, "an unknown path's name is refused");
  return check::report("test_pair_select");
}
