// pair_select.hpp's select_pairs (the vectorised pre-pass of the pair loops) against a
// plain loop over the same buffer: the same places, in the same order, for rows that start
// anywhere (not only at multiples of the vector width), and nothing written past the room
// it is promised.
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "check.hpp"
#include "spinodal/pair_select.hpp"

int main() {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const std::size_t n = 203;
  std::vector<double> x(n), y(n), z(n), h2(n);
  for (std::size_t k = 0; k < n; ++k) {
    x[k] = u(rng);
    y[k] = u(rng);
    z[k] = u(rng);
    const double h = 0.1 + 0.3 * u(rng);  // kernels from 0.1 to 0.4 wide
    h2[k] = h * h;
  }
  int rows = 0;
  for (std::size_t i = 0; i < n; i += 17) {
    for (std::size_t begin : {std::size_t{0}, i + 1, i + 2, i + 3, i + 6, n - 1, n}) {
      if (begin > n) continue;
      const double hi2 = h2[i];
      std::vector<std::uint32_t> want;
      for (std::size_t k = begin; k < n; ++k) {
        const double dx = x[i] - x[k], dy = y[i] - y[k], dz = z[i] - z[k];
        if (dx * dx + dy * dy + dz * dz < (hi2 > h2[k] ? hi2 : h2[k])) want.push_back(k);
      }
      const std::uint32_t guard = 0xDEADBEEF;
      std::vector<std::uint32_t> sel(n - begin + 8 + 4, guard);
      const std::size_t got = spinodal::select_pairs(x[i], y[i], z[i], hi2, x.data(), y.data(),
                                                     z.data(), h2.data(), begin, n, sel.data());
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

  // The margin: every pair whose kernel the pair loops evaluate as non-zero, q = r (1/h) < 1
  // with r = sqrt(r^2) as they compute it, must be selected, also where rounding puts r^2 at
  // or above h^2. Pairs at a few ulps around r = h, for many h; without the margin some of
  // them are lost.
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
          spinodal::select_pairs(0.0, 0.0, 0.0, h * h, bx, zero, zero, h2, 0, 1, sel);
      const double q = std::sqrt(r * r) * (1.0 / h);
      if (q < 1.0) {
        ++edge_pairs;
        lost += kept == 1 ? 0 : 1;
      }
    }
    const double beyond[1] = {h * (1.0 + 1e-9)}, zero[1] = {0.0}, h2[1] = {0.0};
    std::uint32_t sel[16];
    far_kept += static_cast<int>(
        spinodal::select_pairs(0.0, 0.0, 0.0, h * h, beyond, zero, zero, h2, 0, 1, sel));
  }
  check::truth(edge_pairs > 10000, "pairs at the kernel's edge tested");
  check::truth(lost == 0, "no pair with q < 1 dropped at the kernel's edge");
  check::truth(far_kept == 0, "pairs at r = h (1 + 1e-9) dropped");
  return check::report("test_pair_select");
}
