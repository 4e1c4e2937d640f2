// Domain decomposition of one run over MPI ranks (docs/mpi.md).
//
// The periodic box is cut into the cells of the neighbour-search grid of a serial run
// (about Params::cell_particles particles each, from the global particle count). The cells
// are ordered along a Morton (Z-order) curve, and every rank owns one contiguous stretch
// of that curve, cut so that each stretch holds about the same weight. A rank may own
// cells and no particles (a domain that emptied); nothing assumes otherwise. Cutting the
// curve keeps domains compact, so halos stay thin.
//
// The weight is the work the pair passes did on the cell's particles (counted every
// tenth step):
// for each particle, the candidates its neighbour-grid cell examines within the cell's
// largest h (record_work). A vapour particle, with its wide kernel, examines more
// candidates than a liquid one, and the balance shifts as the fluid demixes. The work is
// counted, not timed, so that every run (and every rank) computes the same partition
// from an exact integer histogram. Before the first pass, the weight is the particle count.
//
// The partition is recomputed when the ranks' work (max over mean) exceeds what the last
// partition reached by more than the factor 1 + `rebalance_threshold`.
#pragma once

#include <mpi.h>

#include <array>
#include <cstdint>
#include <vector>

#include "spinodal/cell_grid.hpp"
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

  // Records the work of this rank's own particles in the pass just made on `grid`, which
  // holds the own particles and the ghosts (flags `ghost`).
  void record_work(const Particles& p, const CellGrid& grid, const unsigned char* ghost);

  // Largest ratio of a rank's particle count to the mean (1 = balanced), collective.
  double imbalance(std::size_t n_local) const;
  // The same for the recorded work (the particle count before any is recorded), collective.
  double work_imbalance(std::size_t n_local) const;
  long rebalances() const { return rebalances_; }
  // Counts the partitions made: changes whenever cells may have changed owner.
  long generation() const { return generation_; }
  // The work imbalance rebalance_if_needed last saw (before any repartition).
  double last_work_imbalance() const { return last_work_imbalance_; }

 private:
  void partition(const std::vector<std::int64_t>& weight);

  MPI_Comm comm_;
  int rank_ = 0, size_ = 1;
  std::array<double, 3> box_{}, cs_{};
  std::array<int, 3> nc_{};
  int n_cells_ = 0;
  std::size_t n_global_ = 0;
  double threshold_;
  std::vector<int> curve_;          // cells in Morton order
  std::vector<int> owner_;          // rank owning each cell
  std::vector<std::int64_t> work_;  // work of this rank's particles by cell (empty: none yet)
  static constexpr long kWorkInterval = 10;  // steps between two counts of the work
  long work_counts_ = 0;
  double last_work_imbalance_ = 1.0;
  double partition_imbalance_ = 1.0;  // max over mean of the weights the last partition cut
  long rebalances_ = 0;
  long generation_ = 0;
};

}  // namespace spinodal
