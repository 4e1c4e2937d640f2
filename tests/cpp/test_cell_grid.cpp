// The neighbour search's pair lists against brute force: pair_cells must list every pair
// of cell images that can interact (box distance below the larger of the two cells'
// largest h) exactly once over all cells, for smoothing lengths that vary by a factor of
// six (so both ownership rules, the half shell and the wider cell, are used) and in
// boxes only a few cells wide (so a cell meets several images of another, and itself).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <random>
#include <tuple>
#include <vector>

#include "check.hpp"
#include "spinodal/cell_grid.hpp"

using namespace spinodal;

namespace {

// A pair of cell images, normalised so that both directions give the same key: the two
// cells and the integer image offset (in boxes) of the second relative to the first.
using PairKey = std::tuple<int, int, int, int, int>;

PairKey key(int a, int b, const std::array<int, 3>& image) {
  if (a < b || (a == b && std::make_tuple(image[0], image[1], image[2]) >
                              std::make_tuple(-image[0], -image[1], -image[2])))
    return {a, b, image[0], image[1], image[2]};
  return {b, a, -image[0], -image[1], -image[2]};
}

void compare(std::size_t n, const std::array<double, 3>& box, double cell_edge, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::vector<double> x(n), y(n), z(n), h(n);
  for (std::size_t i = 0; i < n; ++i) {
    x[i] = uni(rng) * box[0];
    y[i] = uni(rng) * box[1];
    z[i] = uni(rng) * box[2];
  }
  CellGrid grid;
  std::vector<std::int64_t> order;
  grid.build(x.data(), y.data(), z.data(), n, box, cell_edge, order);
  // h in cell order: narrow everywhere, wide in a few places (vapour in a liquid).
  for (std::size_t k = 0; k < n; ++k) h[k] = uni(rng) < 0.1 ? 0.3 * uni(rng) + 0.2 : 0.05;
  grid.update_cell_hmax(h.data());

  const auto& cs = grid.cell_size();
  // What pair_cells lists, from every cell.
  std::map<PairKey, int> listed;
  std::vector<NeighbourCell> cells;
  for (int c = 0; c < grid.n_cells(); ++c) {
    if (grid.cell_begin(c) == grid.cell_end(c)) continue;
    grid.pair_cells(c, cells);
    check::truth(!cells.empty() && cells[0].cell == c && cells[0].shift[0] == 0.0 &&
                     cells[0].shift[1] == 0.0 && cells[0].shift[2] == 0.0,
                 "a cell's own particles come first");
    for (std::size_t k = 1; k < cells.size(); ++k) {
      const NeighbourCell& nc_k = cells[k];
      const std::array<int, 3> image = {static_cast<int>(std::lround(nc_k.shift[0] / box[0])),
                                        static_cast<int>(std::lround(nc_k.shift[1] / box[1])),
                                        static_cast<int>(std::lround(nc_k.shift[2] / box[2]))};
      ++listed[key(c, nc_k.cell, image)];
    }
  }
  // Brute force: every pair of non-empty cells and every image within reach.
  std::map<PairKey, int> wanted;
  for (int a = 0; a < grid.n_cells(); ++a) {
    if (grid.cell_begin(a) == grid.cell_end(a)) continue;
    const auto lo_a = grid.cell_origin(a);
    for (int b = 0; b < grid.n_cells(); ++b) {
      if (grid.cell_begin(b) == grid.cell_end(b)) continue;
      const auto lo_b = grid.cell_origin(b);
      const double reach = std::max(grid.cell_hmax(a), grid.cell_hmax(b));
      for (int ix = -2; ix <= 2; ++ix)
        for (int iy = -2; iy <= 2; ++iy)
          for (int iz = -2; iz <= 2; ++iz) {
            if (a == b && ix == 0 && iy == 0 && iz == 0) continue;  // the cell itself
            const std::array<int, 3> image = {ix, iy, iz};
            double gap2 = 0.0;
            for (int d = 0; d < 3; ++d) {
              const double lo = lo_b[d] + image[d] * box[d];
              const double g = std::max({0.0, lo - (lo_a[d] + cs[d]), lo_a[d] - (lo + cs[d])});
              gap2 += g * g;
            }
            if (gap2 < reach * reach) wanted[key(a, b, image)] = 1;
          }
    }
  }
  std::size_t twice = 0, missing = 0, extra = 0;
  for (const auto& [k, count] : listed) {
    if (count > 1) ++twice;
    if (!wanted.count(k)) ++extra;
  }
  for (const auto& [k, count] : wanted)
    if (!listed.count(k)) ++missing;
  check::truth(twice == 0, "no pair of cell images is listed twice");
  check::truth(missing == 0, "every pair of cell images within reach is listed");
  check::truth(extra == 0, "no pair beyond reach is listed");
  check::truth(!wanted.empty(), "the test set has pairs");
}

}  // namespace

int main() {
  compare(3000, {1.0, 0.8, 1.2}, 0.1, 5);  // 10 x 8 x 12 cells
  compare(400, {1.0, 1.0, 0.6}, 0.25, 9);  // 4 x 4 x 2 cells: several images of each cell
  return check::report("test_cell_grid");
}
