#include "spinodal/cell_grid.hpp"

#include <algorithm>
#include <cmath>

namespace spinodal {

void CellGrid::build(const double* x, const double* y, const double* z, std::size_t n,
                     const std::array<double, 3>& box, double cell_size_target,
                     std::vector<std::int64_t>& order) {
  box_ = box;
  // Keep the number of cells below about 2N so empty cells cost little.
  double target = cell_size_target;
  const double volume = box[0] * box[1] * box[2];
  const double min_size =
      std::cbrt(volume / (2.0 * static_cast<double>(std::max<std::size_t>(n, 1))));
  target = std::max(target, min_size);
  for (int d = 0; d < 3; ++d) {
    nc_[d] = std::max(1, static_cast<int>(std::floor(box[d] / target)));
    cs_[d] = box[d] / nc_[d];
  }
  n_cells_ = nc_[0] * nc_[1] * nc_[2];

  cell_of_.resize(n);
  std::vector<std::size_t> count(static_cast<std::size_t>(n_cells_) + 1, 0);
  const double inv[3] = {1.0 / cs_[0], 1.0 / cs_[1], 1.0 / cs_[2]};
  for (std::size_t i = 0; i < n; ++i) {
    int ix = std::min(nc_[0] - 1, static_cast<int>(x[i] * inv[0]));
    int iy = std::min(nc_[1] - 1, static_cast<int>(y[i] * inv[1]));
    int iz = std::min(nc_[2] - 1, static_cast<int>(z[i] * inv[2]));
    const int c = (ix * nc_[1] + iy) * nc_[2] + iz;
    cell_of_[i] = c;
    ++count[c + 1];
  }
  start_.assign(count.size(), 0);
  for (int c = 0; c < n_cells_; ++c) start_[c + 1] = start_[c] + count[c + 1];
  std::vector<std::size_t> fill(start_.begin(), start_.end() - 1);
  order.resize(n);
  for (std::size_t i = 0; i < n; ++i) order[fill[cell_of_[i]]++] = static_cast<std::int64_t>(i);
}

void CellGrid::update_cell_hmax(const double* h) {
  hmax_.assign(n_cells_, 0.0);
  global_hmax_ = 0.0;
  for (int c = 0; c < n_cells_; ++c) {
    double m = 0.0;
    for (std::size_t i = start_[c]; i < start_[c + 1]; ++i) m = std::max(m, h[i]);
    hmax_[c] = m;
    global_hmax_ = std::max(global_hmax_, m);
  }
}

std::array<double, 3> CellGrid::cell_origin(int c) const {
  const int iz = c % nc_[2];
  const int iy = (c / nc_[2]) % nc_[1];
  const int ix = c / (nc_[1] * nc_[2]);
  return {ix * cs_[0], iy * cs_[1], iz * cs_[2]};
}

void CellGrid::neighbour_cells(int c, double radius, std::vector<NeighbourCell>& out) const {
  list_cells(c, radius, false, out);
}

void CellGrid::pair_cells(int c, std::vector<NeighbourCell>& out) const {
  list_cells(c, kOwnerRatio * hmax_[c], true, out);
}

void CellGrid::list_cells(int c, double radius, bool owned_pairs,
                          std::vector<NeighbourCell>& out) const {
  out.clear();
  const int ic[3] = {c / (nc_[1] * nc_[2]), (c / nc_[2]) % nc_[1], c % nc_[2]};
  // Per dimension and offset o in [-k, k]: the wrapped cell index, the periodic shift and
  // the smallest gap between the two cells' extents, computed once per call so that the
  // loop over offsets below is lookups. (Thread-local scratch: no allocation per call.)
  struct Axis {
    std::vector<int> index;
    std::vector<double> shift, gap2;
  };
  thread_local Axis axis_scratch[3];
  Axis* axis = axis_scratch;  // one thread-local lookup, not one per use
  int k[3];
  for (int d = 0; d < 3; ++d) {
    k[d] = static_cast<int>(std::ceil(radius / cs_[d]));
    Axis& a = axis[d];
    a.index.resize(2 * k[d] + 1);
    a.shift.resize(2 * k[d] + 1);
    a.gap2.resize(2 * k[d] + 1);
    for (int o = -k[d]; o <= k[d]; ++o) {
      const int raw = ic[d] + o;
      const int wrapped = ((raw % nc_[d]) + nc_[d]) % nc_[d];
      const double gap = std::max(0, std::abs(o) - 1) * cs_[d];
      a.index[o + k[d]] = wrapped;
      a.shift[o + k[d]] = static_cast<double>((raw - wrapped) / nc_[d]) * box_[d];
      a.gap2[o + k[d]] = gap * gap;
    }
  }
  const double r2 = radius * radius;
  const double h_c = hmax_[c];
  auto push = [&](int cj, int dx, int dy, int dz, double dmin2) {
    const double s[3] = {axis[0].shift[dx + k[0]], axis[1].shift[dy + k[1]],
                         axis[2].shift[dz + k[2]]};
    const int j[3] = {axis[0].index[dx + k[0]], axis[1].index[dy + k[1]], axis[2].index[dz + k[2]]};
    out.push_back({start_[cj],
                   start_[cj + 1],
                   {s[0], s[1], s[2]},
                   {j[0] * cs_[0] + s[0], j[1] * cs_[1] + s[1], j[2] * cs_[2] + s[2]},
                   dmin2,
                   cj});
  };
  // For owned pairs, the cell itself (offset 0) comes first.
  if (owned_pairs) push(c, 0, 0, 0, 0.0);
  for (int dx = -k[0]; dx <= k[0]; ++dx) {
    const double gx2 = axis[0].gap2[dx + k[0]];
    if (gx2 >= r2) continue;
    const int jx = axis[0].index[dx + k[0]];
    for (int dy = -k[1]; dy <= k[1]; ++dy) {
      const double gxy2 = gx2 + axis[1].gap2[dy + k[1]];
      if (gxy2 >= r2) continue;
      const int jxy = (jx * nc_[1] + axis[1].index[dy + k[1]]) * nc_[2];
      // Only the offsets in z whose gap fits in what the radius leaves.
      const int kz = std::min(k[2], static_cast<int>(std::ceil(std::sqrt(r2 - gxy2) / cs_[2])) + 1);
      for (int dz = -kz; dz <= kz; ++dz) {
        const double dmin2 = gxy2 + axis[2].gap2[dz + k[2]];
        if (dmin2 >= r2) continue;
        const int cj = jxy + axis[2].index[dz + k[2]];
        if (start_[cj] == start_[cj + 1]) continue;  // empty cell
        if (owned_pairs) {
          // A pair of cells whose largest h differ by more than kOwnerRatio belongs to
          // the wider one, whose own search radius reaches the other; any other pair to
          // the cell that sees the other at a positive offset (a half shell, which keeps
          // every cell's buffer about equally long for the vectorised loops).
          const double h_j = hmax_[cj];
          const bool positive = dx > 0 || (dx == 0 && (dy > 0 || (dy == 0 && dz > 0)));
          const bool owned = h_c > kOwnerRatio * h_j || (h_j <= kOwnerRatio * h_c && positive);
          if (!owned || dmin2 >= std::max(h_c, h_j) * std::max(h_c, h_j)) continue;
        }
        push(cj, dx, dy, dz, dmin2);
      }
    }
  }
}

}  // namespace spinodal
