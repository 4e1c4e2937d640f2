// How the particles of one run are spread over processes. Simulation::compute_state calls
// the hooks below at fixed points of every step, so one code serves both cases:
//   distribute     particles to the rank that owns their place (after the drift)
//   add_ghosts     copies of other ranks' particles that interact with this rank's
//   reorder        after the cell sort permuted the particles (ghosts included)
//   before_density / density_complete
//                  around the density pass: false when an h outgrew the halo, and the
//                  search and the pass must be redone
//   after_density  the ghosts' smoothing lengths and densities from their owners
//   after_forces   after the force pass (the work of the pass, for the next partition)
//   drop_ghosts    at the end of the state's computation (RKL2's stages come before)
// This class is a single process holding every particle, with no ghosts: every hook does
// nothing. A run across MPI ranks is make_distributed's (mpi/distributed.cpp).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "spinodal/cell_grid.hpp"
#include "spinodal/communicator.hpp"
#include "spinodal/conduction.hpp"
#include "spinodal/params.hpp"
#include "spinodal/particles.hpp"
#include "spinodal/timers.hpp"

namespace spinodal {

// Counters of a run across MPI ranks (this rank's, unless said otherwise).
struct MpiStats {
  int ranks = 1, rank = 0;
  long ghosts = 0;                      // ghosts received, summed over steps
  long halo_doubles = 0;                // doubles sent in halo exchanges, summed over steps
  long halo_particles = 0;              // ghosts sent (per destination), summed over steps
  long halo_neighbours = 0;             // ranks in the halo's neighbour graph (last step)
  long halo_graph_builds = 0;           // neighbour graphs built (mpi/neighbour_graph.hpp)
  long migrated = 0;                    // particles that left this rank
  long halo_redone = 0;                 // halo exchanges redone because an h outgrew the margin
  double halo_selection_seconds = 0.0;  // choosing ghosts (in the communication time)
  long rebalances = 0;                  // repartitions of the cells
  double halo_margin = 0.0;             // the present margin (mpi/halo.hpp)
  double imbalance = 1.0;               // largest owned count over the mean, all ranks (last step)
  double work_imbalance = 1.0;  // the same for the counted pair work (mpi/domain.hpp), last step
};

class Decomposition {
 public:
  virtual ~Decomposition() = default;
  virtual const Communicator& comm() const {
    static const Communicator one_process;
    return one_process;
  }
  virtual MpiStats stats() const { return {}; }

  virtual void distribute(Particles& /*p*/) {}
  virtual void add_ghosts(Particles& /*p*/) {}
  virtual void reorder(const std::vector<std::int64_t>& /*order*/) {}
  // One flag per particle in the present order (1: a ghost), or nullptr: no ghosts.
  virtual const unsigned char* ghost_flags() const { return nullptr; }
  virtual void before_density(const Particles& /*p*/) {}
  virtual bool density_complete(Particles& /*p*/) { return true; }
  virtual void after_density(Particles& /*p*/, bool /*velocity_gradient*/) {}
  virtual void after_forces(const Particles& /*p*/, const CellGrid& /*grid*/) {}
  virtual void drop_ghosts(Particles& /*p*/) {}
  // The exchanges RKL2's stages need (conduction.hpp), or nullptr: none.
  virtual const ConductionSync* conduction_sync() const { return nullptr; }
};

// One run across the ranks of MPI_COMM_WORLD (docs/mpi.md). p holds all particles, in
// the box, on every rank; it keeps this rank's. Communication time goes to `timers`.
// Throws std::invalid_argument in an engine built without MPI.
std::unique_ptr<Decomposition> make_distributed(Particles& p, const std::array<double, 3>& box,
                                                const Params& params, Timers& timers);

// MPI, if this process started it (a distributed Simulation does): finalize at a clean
// exit; abort the whole job when one rank fails (the others would wait for it forever).
// No-ops without MPI or when MPI was never started.
void finalize_mpi();
void abort_mpi(int code);

}  // namespace spinodal
