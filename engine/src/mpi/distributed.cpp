// A run across MPI ranks (docs/mpi.md): the Decomposition (decomposition.hpp) whose hooks
// Simulation::compute_state calls. What one distributed computation of the state does:
//   wrap, rebalance if the ranks' work drifted apart, migrate (domain.hpp)
//   halo exchange 1: ghosts with positions, v_pred, m, h, u_pred (halo.hpp)
//   cell sort of own particles + ghosts, density pass for the own particles
//   if an h grew past the halo margin anywhere: widen the margin, redo from exchange 1
//   halo exchange 2: h, rho, f, div v, curl v of the ghosts
//   equation of state for all, force pass (pairs with ghosts counted for the own side;
//   what the pass adds to ghosts is dropped with them)
//   the work of the own particles recorded for the next repartition (domain.hpp)
//   RKL2 conduction, if this step takes it: each stage exchanges the ghosts' values
//   ghosts removed.
#include <algorithm>
#include <chrono>

#include "spinodal/decomposition.hpp"
#include "spinodal/mpi/communicator.hpp"
#include "spinodal/mpi/domain.hpp"
#include "spinodal/mpi/halo.hpp"

namespace spinodal {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Halo margin: room for h to grow in one solve (the prediction from continuity is
// usually good to far better than 1 %); a wider one costs ghosts, a narrower one redone
// exchanges.
constexpr double kMinMargin = 1.05;

class Distributed final : public Decomposition {
 public:
  Distributed(Particles& p, const std::array<double, 3>& box, const Params& params, Timers& timers)
      : comm_(mpi_world(), &timers.communication),
        domain_(comm_.mpi(), box, p.n, params.cell_particles),
        timers_(timers) {
    domain_.partition_all(p.pos.x(), p.pos.y(), p.pos.z(), p.n);
    std::vector<std::size_t> keep;
    for (std::size_t i = 0; i < p.n; ++i)
      if (domain_.owner_of(p.pos.x()[i], p.pos.y()[i], p.pos.z()[i]) == domain_.rank())
        keep.push_back(i);
    keep_particles(p, keep);
    // RKL2 across ranks (conduction.hpp): its stages run while the ghosts are present.
    sync_.global_min = [this](double v) {
      comm_.reduce(&v, 1, Reduction::min);
      return v;
    };
    sync_.ghost_values = [this](double* values) {
      counted([&] { halo_.update_ghost_values(values, domain_); });
    };
  }

  const Communicator& comm() const override { return comm_; }

  void distribute(Particles& p) override {
    const auto t0 = Clock::now();
    domain_.rebalance_if_needed(p);
    migrated_ += static_cast<long>(domain_.migrate(p));
    imbalance_ = domain_.imbalance(p.n);
    timers_.communication += seconds_since(t0);
  }

  void add_ghosts(Particles& p) override {
    counted([&] { halo_.exchange(p, domain_, margin_); });
  }
  void reorder(const std::vector<std::int64_t>& order) override { halo_.reorder(order); }
  const unsigned char* ghost_flags() const override { return halo_.ghost_flags().data(); }
  void before_density(const Particles& p) override { h_predicted_ = p.h; }

  bool density_complete(Particles& p) override {
    const auto t0 = Clock::now();
    const double growth = largest_h_growth(p, h_predicted_, halo_.ghost_flags(), comm_.mpi());
    timers_.communication += seconds_since(t0);
    if (growth > margin_) {
      // Some h grew past what the halo holds: its density misses neighbours. Back to the
      // predicted h and a halo wide enough for it.
      p.h = h_predicted_;
      halo_.drop(p);
      ++halo_.stats().redone;
      margin_ = 1.1 * growth;
      return false;
    }
    // Next step's margin: twice the growth this step needed, never below the minimum. (At
    // 1.2 x growth the margin never fell below 1.2 after one redone exchange, which at
    // N = 1e5, N_ngb = 250 in a demixed state meant 0.51 ghosts per particle.)
    margin_ = std::max(kMinMargin, std::min(margin_, 1.0 + 2.0 * (growth - 1.0)));
    return true;
  }

  void after_density(Particles& p, bool velocity_gradient) override {
    counted([&] { halo_.update_after_density(p, domain_, velocity_gradient); });
  }
  void after_forces(const Particles& p, const CellGrid& grid) override {
    domain_.record_work(p, grid, halo_.ghost_flags().data());
  }
  void drop_ghosts(Particles& p) override { halo_.drop(p); }
  const ConductionSync* conduction_sync() const override { return &sync_; }

  MpiStats stats() const override {
    const HaloStats& h = halo_.stats();
    MpiStats out;
    out.ranks = domain_.size();
    out.rank = domain_.rank();
    out.ghosts = h.ghosts;
    out.halo_doubles = h.sent_doubles;
    out.halo_particles = h.sent_particles;
    out.halo_neighbours = h.neighbour_ranks;
    out.halo_graph_builds = h.graph_builds;
    out.migrated = migrated_;
    out.halo_redone = h.redone;
    out.halo_selection_seconds = h.selection_seconds;
    out.rebalances = domain_.rebalances();
    out.halo_margin = margin_;
    out.imbalance = imbalance_;
    out.work_imbalance = domain_.last_work_imbalance();
    return out;
  }

 private:
  // Runs a halo exchange, its time counted as communication.
  template <class F>
  void counted(F&& exchange) {
    const double before = halo_.stats().seconds;
    exchange();
    timers_.communication += halo_.stats().seconds - before;
  }

  MpiCommunicator comm_;
  Domain domain_;
  Halo halo_;
  Timers& timers_;
  double margin_ = kMinMargin;
  long migrated_ = 0;
  double imbalance_ = 1.0;
  std::vector<double> h_predicted_;
  ConductionSync sync_;
};

}  // namespace

std::unique_ptr<Decomposition> make_distributed(Particles& p, const std::array<double, 3>& box,
                                                const Params& params, Timers& timers) {
  return std::make_unique<Distributed>(p, box, params, timers);
}

}  // namespace spinodal
