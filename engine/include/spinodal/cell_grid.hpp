// Neighbour search: a uniform grid of cells over the periodic box.
//
// Particles are kept sorted by cell, so the particles of one cell are a contiguous
// index range and the pair loops stream through memory. Cells are smaller than the
// smoothing lengths (about h/2), and each cell visits the cells within the search
// radius it needs; a cell that is visited twice through different periodic images (in
// a box only a few cells wide) is handled correctly because every visit carries its own
// image shift.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace spinodal {

// A cell to visit from a given cell, with the periodic shift to add to its particles'
// positions, its shifted box corner (for particle-to-box pruning) and the squared
// minimum distance between the two cell boxes.
struct NeighbourCell {
  std::size_t begin, end;  // its particles' index range
  double shift[3];         // added to its particles' positions
  double lo[3];            // lower corner of the shifted cell box
  double dmin2;
  int cell;
};

class CellGrid {
 public:
  // Sorts particles into cells of edge about `cell_size_target`. Positions must lie in
  // [0, L). Returns in `order` the permutation to apply to the particle arrays (new index
  // k holds old particle order[k]); stable, so equal input gives equal output.
  void build(const double* x, const double* y, const double* z, std::size_t n,
             const std::array<double, 3>& box, double cell_size_target,
             std::vector<std::int64_t>& order);

  // Largest smoothing length of every cell (after the particles are in cell order).
  void update_cell_hmax(const double* h);

  int n_cells() const { return n_cells_; }
  std::size_t memory_bytes() const {
    return start_.capacity() * sizeof(std::size_t) + hmax_.capacity() * sizeof(double) +
           cell_of_.capacity() * sizeof(int);
  }
  std::size_t cell_begin(int c) const { return start_[c]; }
  std::size_t cell_end(int c) const { return start_[c + 1]; }
  double cell_hmax(int c) const { return hmax_[c]; }
  double global_hmax() const { return global_hmax_; }
  const std::array<double, 3>& box() const { return box_; }
  const std::array<double, 3>& cell_size() const { return cs_; }

  // Squared distance from a point to the cell box with lower corner `lo`.
  double gap2(const double* lo, double x, double y, double z) const {
    const double gx = std::max({0.0, lo[0] - x, x - lo[0] - cs_[0]});
    const double gy = std::max({0.0, lo[1] - y, y - lo[1] - cs_[1]});
    const double gz = std::max({0.0, lo[2] - z, z - lo[2] - cs_[2]});
    return gx * gx + gy * gy + gz * gz;
  }
  // ... to a neighbour cell's (shifted) box.
  double box_gap2(const NeighbourCell& nc, double x, double y, double z) const {
    return gap2(nc.lo, x, y, z);
  }

  // Lower corner of a cell.
  std::array<double, 3> cell_origin(int c) const;

  // Cells within `radius` of cell c (box to box), each visit with its periodic image.
  void neighbour_cells(int c, double radius, std::vector<NeighbourCell>& out) const;

  // The cells whose pairs with cell c the pair-symmetric loops handle from c: c itself
  // first, then every cell image c' within max(hmax_c, hmax_c') of c that c owns: c' at
  // a positive offset (a half shell), unless one of the two has a largest h more than
  // kOwnerRatio times the other's, which then owns the pair. Every pair of cell images
  // is listed exactly once, and each cell searches only within kOwnerRatio times its
  // own largest h, so a wide vapour particle does not widen the search of every cell.
  static constexpr double kOwnerRatio = 1.5;
  void pair_cells(int c, std::vector<NeighbourCell>& out) const;

  // The candidates of cell c's particles among `cells` (from neighbour_cells or
  // pair_cells): calls visit(j, xj, yj, zj) for every particle j there, shifted to its
  // image, that lies within max(reach_cell, reach_of(j)) of c's box. The buffers of the
  // pair loops are filled this way; c's own particles always pass (gap 0).
  template <class ReachOf, class Visit>
  void for_each_candidate(int c, const std::vector<NeighbourCell>& cells, const double* x,
                          const double* y, const double* z, double reach_cell, ReachOf&& reach_of,
                          Visit&& visit) const {
    const auto lo = cell_origin(c);
    for (const NeighbourCell& nc : cells) {
      for (std::size_t j = nc.begin; j < nc.end; ++j) {
        const double xj = x[j] + nc.shift[0], yj = y[j] + nc.shift[1], zj = z[j] + nc.shift[2];
        const double reach = std::max(reach_cell, reach_of(j));
        if (gap2(lo.data(), xj, yj, zj) < reach * reach) visit(j, xj, yj, zj);
      }
    }
  }

 private:
  void list_cells(int c, double radius, bool owned_pairs, std::vector<NeighbourCell>& out) const;

  std::array<double, 3> box_{};
  std::array<double, 3> cs_{};
  std::array<int, 3> nc_{};
  int n_cells_ = 0;
  std::vector<std::size_t> start_;
  std::vector<double> hmax_;
  double global_hmax_ = 0.0;
  std::vector<int> cell_of_;  // scratch: cell of every particle before sorting
};

}  // namespace spinodal
