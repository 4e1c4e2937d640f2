// pair_select.hpp's select_pairs (the vectorised pre-pass of the pair loops) against a
// plain loop over the same buffer: the same places, in the same order, for rows that start
// anywhere (not only at multiples of the vector width), and nothing written past the room
// it is promised.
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

  // The margin: a pair just inside a kernel by rounding is kept; one clearly beyond both
  // kernels is not (it would add only zeros).
  const double bx[2] = {0.2 * (1.0 - 1e-15), 0.2 * (1.0 + 1e-9)}, zero2[2] = {0.0, 0.0};
  const double h2s[2] = {0.0, 0.0};
  std::uint32_t sel[16];
  const std::size_t kept =
      spinodal::select_pairs(0.0, 0.0, 0.0, 0.04, bx, zero2, zero2, h2s, 0, 2, sel);
  check::truth(kept == 1 && sel[0] == 0, "r just below h kept, r = h (1 + 1e-9) dropped");
  return check::report("test_pair_select");
}
