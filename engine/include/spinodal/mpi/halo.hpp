// The halo of one rank's domain (mpi/domain.hpp): ghost copies of the other ranks' particles
// that can interact with a particle the rank owns, for the density and force passes.
//
// A pair (i, j) enters a pass when r_ij < max(h_i, h_j) (the force pass; the density
// pass needs r_ij < h_i only). Rank s sends its particle j to rank r when j lies within
// margin * max(H_C, h_j) of a cell C of r, where H_C is the largest predicted h of the
// particles in C and margin > 1 leaves room for the h solve to grow h. After the solve,
// every rank checks that no h grew past margin times its prediction (check_reach); when
// one did, the caller widens the margin and redoes the exchange, so kernels wider than a
// domain (dilute vapour, h up to the box) work: then every particle becomes a ghost, and
// the periodic images are handled by the neighbour grid, which spans the whole box.
//
// Two exchanges per step: exchange() before the density pass sends positions, predicted
// velocities, masses, h and predicted u (the ghosts' density-pass sums are discarded);
// update_after_density() sends h, rho, f, div v and curl v, from which each rank computes
// the ghosts' P, T, c and Balsara factors itself, for the force pass. RKL2 conduction adds
// one exchange of a single value per ghost for each of its stages. Every exchange goes to
// the ranks of the neighbour graph only (neighbour_graph.hpp), and the largest h of the
// cells comes from those ranks' cells near this rank's, not from every cell.
#pragma once

#include <mpi.h>

#include <cstdint>
#include <vector>

#include "spinodal/mpi/domain.hpp"
#include "spinodal/mpi/neighbour_graph.hpp"
#include "spinodal/particles.hpp"

namespace spinodal {

struct HaloStats {
  long ghosts = 0;                 // ghosts received, summed over steps
  long sent_doubles = 0;           // doubles this rank sent in all exchanges
  long sent_particles = 0;         // particles this rank sent as ghosts (counted per rank)
  long neighbour_ranks = 0;        // neighbours in the present graph
  long graph_builds = 0;           // neighbour graphs built
  long redone = 0;                 // exchanges redone with a wider margin
  double seconds = 0.0;            // wall time in selection and exchanges
  double selection_seconds = 0.0;  // of which choosing the ghosts (no communication)
};

// A remote cell image that particles of one of this rank's cells may have to reach:
// its owner, the lower corner of the image and the reach it demands (0: only the
// sending particle's own h decides).
struct HaloTarget {
  int rank;
  double lo[3];
  double reach;
};

class Halo {
 public:
  // Appends the ghosts to p, which must hold the rank's own particles only (collective).
  void exchange(Particles& p, const Domain& domain, double margin);
  // After p was permuted (new index k holds old order[k]): where the ghosts and the
  // particles sent are now.
  void reorder(const std::vector<std::int64_t>& order);
  // Ghost flags in the present order (1 = ghost), for the density pass.
  const std::vector<unsigned char>& ghost_flags() const { return ghost_; }
  // h, rho, f (and div v, curl v when velocity_gradient) of every ghost from its owner.
  void update_after_density(Particles& p, const Domain& domain, bool velocity_gradient);
  // values[ghost] from its owner's values, for every ghost: one array (conduction's
  // RKL2 stages, conduction.hpp).
  void update_ghost_values(double* values, const Domain& domain);
  // Removes the ghosts, keeping the rank's own particles in their present order.
  void drop(Particles& p);
  std::size_t n_owned() const { return n_owned_; }
  std::size_t n_ghosts() const { return ghost_slot_.size(); }
  // Particles the last exchange sent to rank r.
  std::size_t n_sent(int r) const {
    return r < static_cast<int>(send_.size()) ? send_[r].size() : 0;
  }
  const HaloStats& stats() const { return stats_; }
  HaloStats& stats() { return stats_; }
  // The graph of the last exchange (its neighbours are the only ranks it involves).
  const NeighbourGraph& graph() const { return graph_; }

 private:
  // Sends the neighbours my cells' largest h, receives theirs into H_; returns the remote
  // cells received.
  std::vector<int> exchange_cell_h(const Domain& d);

  std::size_t n_owned_ = 0;
  std::vector<std::vector<std::size_t>> send_;  // per rank: local indices of particles sent
  std::vector<std::size_t> ghost_slot_;         // local index of every ghost, in arrival order
  std::vector<unsigned char> ghost_;
  HaloStats stats_;
  NeighbourGraph graph_;
  std::vector<double> H_;                         // by cell: largest h (0 outside use)
  std::vector<std::vector<HaloTarget>> targets_;  // by cell (empty outside use)
};

// The largest h_final / h_predicted over every rank's own particles (collective).
double largest_h_growth(const Particles& p, const std::vector<double>& h_predicted,
                        const std::vector<unsigned char>& ghost, MPI_Comm comm);

}  // namespace spinodal
