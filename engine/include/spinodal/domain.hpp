// Domain decomposition of one run over MPI ranks (docs/mpi.md).
//
// The periodic box is cut into the cells of the neighbour-search grid of a serial run
// (about Params::cell_particles particles each, from the global particle count). The cells
// are ordered along a Morton (Z-order) curve, and every rank owns one contiguous stretch
// of that curve, cut so that each stretch holds about the same weight: the particle
// count, which is what the pair passes cost at a fixed N_ngb (a liquid cell holds more
// particles than a vapour cell and costs more in proportion). A rank may own cells and
// no particles (a domain that emptied); nothing assumes otherwise. Cutting the curve
// keeps domains compact, so halos stay thin.
//
// The partition is recomputed when the particle counts of the ranks differ by more than
// `rebalance_threshold` (max over mean), from an exact (integer) histogram, so that every
// rank computes the same partition.
#pragma once

#include <mpi.h>

#include <array>
#include <cstdint>
#include <vector>

#include "spinodal/particles.hpp"

namespace spinodal {

class Domain {
 public:
  // The cell grid for n_global particles in `box`, as CellGrid::build sizes it.
  Domain(MPI_Comm comm, const std::array<double, 3>& box, std::size_t n_global,
         double cell_particles, double rebalance_threshold = 0.05);

  int rank() const { return rank_; }
  int size() const { return size_; }
  MPI_Comm comm() const { return comm_; }
  std::size_t n_global() const { return n_global_; }

  // Cells: index (ix * ny + iy) * nz + iz, as in CellGrid.
  int n_cells() const { return n_cells_; }
  const std::array<int, 3>& cells_per_side() const { return nc_; }
  const std::array<double, 3>& cell_size() const { return cs_; }
  const std::array<double, 3>& box() const { return box_; }
  int cell_of(double x, double y, double z) const;
  int owner_of_cell(int c) const { return owner_[c]; }
  int owner_of(double x, double y, double z) const { return owner_[cell_of(x, y, z)]; }

  // Partition from the positions of all n_global particles (given to every rank).
  void partition_all(const double* x, const double* y, const double* z, std::size_t n);
  // Repartition from the particles every rank holds (collective); returns true when done.
  bool rebalance_if_needed(const Particles& p);
  // Sends every particle whose cell another rank owns to that rank (collective).
  // Positions must lie in the box. Returns the number of particles that left.
  std::size_t migrate(Particles& p);

  // Largest ratio of a rank's particle count to the mean (1 = balanced), collective.
  double imbalance(std::size_t n_local) const;
  long rebalances() const { return rebalances_; }

 private:
  void partition(const std::vector<std::int64_t>& weight);

  MPI_Comm comm_;
  int rank_ = 0, size_ = 1;
  std::array<double, 3> box_{}, cs_{};
  std::array<int, 3> nc_{};
  int n_cells_ = 0;
  std::size_t n_global_ = 0;
  double threshold_;
  std::vector<int> curve_;  // cells in Morton order
  std::vector<int> owner_;  // rank owning each cell
  long rebalances_ = 0;
};

}  // namespace spinodal
