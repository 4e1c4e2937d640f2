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

void CellGrid::neighbour_cells(int c, double radius, bool use_target_hmax,
                               std::vector<NeighbourCell>& out, bool half_shell) const {
  out.clear();
  const int ic[3] = {c / (nc_[1] * nc_[2]), (c / nc_[2]) % nc_[1], c % nc_[2]};
  int k[3];
  for (int d = 0; d < 3; ++d) k[d] = static_cast<int>(std::ceil(radius / cs_[d]));
  const double r2 = radius * radius;
  for (int dx = -k[0]; dx <= k[0]; ++dx) {
    const double gx = std::max(0, std::abs(dx) - 1) * cs_[0];
    const int jx_raw = ic[0] + dx;
    const int jx = ((jx_raw % nc_[0]) + nc_[0]) % nc_[0];
    const double sx = static_cast<double>((jx_raw - jx) / nc_[0]) * box_[0];
    for (int dy = -k[1]; dy <= k[1]; ++dy) {
      const double gy = std::max(0, std::abs(dy) - 1) * cs_[1];
      const int jy_raw = ic[1] + dy;
      const int jy = ((jy_raw % nc_[1]) + nc_[1]) % nc_[1];
      const double sy = static_cast<double>((jy_raw - jy) / nc_[1]) * box_[1];
      for (int dz = -k[2]; dz <= k[2]; ++dz) {
        if (half_shell && (dx < 0 || (dx == 0 && (dy < 0 || (dy == 0 && dz < 0))))) continue;
        const double gz = std::max(0, std::abs(dz) - 1) * cs_[2];
        const double dmin2 = gx * gx + gy * gy + gz * gz;
        if (dmin2 >= r2) continue;
        const int jz_raw = ic[2] + dz;
        const int jz = ((jz_raw % nc_[2]) + nc_[2]) % nc_[2];
        const double sz = static_cast<double>((jz_raw - jz) / nc_[2]) * box_[2];
        const int cj = (jx * nc_[1] + jy) * nc_[2] + jz;
        if (start_[cj] == start_[cj + 1]) continue;  // empty cell
        if (use_target_hmax) {
          const double reach = std::max(hmax_[c], hmax_[cj]);
          if (dmin2 >= reach * reach) continue;
        }
        const double lo[3] = {jx * cs_[0] + sx, jy * cs_[1] + sy, jz * cs_[2] + sz};
        out.push_back({start_[cj], start_[cj + 1], {sx, sy, sz}, {lo[0], lo[1], lo[2]}, dmin2, cj});
      }
    }
  }
}

}  // namespace spinodal
