// The parts of Simulation that span MPI ranks (simulation.hpp, docs/mpi.md): the start-up
// partition, the distributed neighbour search, density and force passes, the global
// reductions and the gather of fields to rank 0. Built only with SPINODAL_MPI.
//
// One distributed compute_state:
//   wrap, rebalance if the ranks' work drifted apart, migrate (mpi/domain.hpp)
//   halo exchange 1: ghosts with positions, v_pred, m, h, u_pred (mpi/halo.hpp)
//   cell sort of own particles + ghosts, density pass for the own particles
//   if an h grew past the halo margin anywhere: widen the margin, redo from exchange 1
//   halo exchange 2: h, rho, f, div v, curl v of the ghosts
//   equation of state for all, force pass (pairs with ghosts counted for the own side;
//   what the pass adds to ghosts is dropped with them)
//   the work of the own particles recorded for the next repartition (mpi/domain.hpp)
//   RKL2 conduction, if this step takes it: each stage exchanges the ghosts' values
//   ghosts removed.
#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <stdexcept>

#include "spinodal/errors.hpp"
#include "spinodal/forces.hpp"
#include "spinodal/mpi/domain.hpp"
#include "spinodal/mpi/exchange.hpp"
#include "spinodal/mpi/halo.hpp"
#include "spinodal/mpi/particle_rows.hpp"
#include "spinodal/simulation.hpp"
#include "spinodal/thermodynamics.hpp"

namespace spinodal {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// CPU seconds of this process: the work of the passes, whatever else shares the cores
// (wall time on a busy machine is not).
double cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// Halo margin: room for h to grow in one solve (the prediction from continuity is
// usually good to far better than 1 %); a wider one costs ghosts, a narrower one redone
// exchanges.
constexpr double kMinMargin = 1.05;

MPI_Comm world() {
  int initialized = 0;
  MPI_Initialized(&initialized);
  if (!initialized) {
    // Python drives the engine from one thread (mpi4py, if used, initialises first).
    int provided = 0;
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
  }
  return MPI_COMM_WORLD;
}

}  // namespace

struct Simulation::Distributed {
  Distributed(const std::array<double, 3>& box, std::size_t n, double cell_particles)
      : domain(world(), box, n, cell_particles) {}
  Domain domain;
  Halo halo;
  double margin = kMinMargin;
  long migrated = 0;
  double imbalance = 1.0;
  std::vector<double> h_predicted;
  ConductionSync conduction_sync;
};

void finalize_mpi() {
  int initialized = 0, finalized = 0;
  MPI_Initialized(&initialized);
  MPI_Finalized(&finalized);
  if (initialized && !finalized) MPI_Finalize();
}

void abort_mpi(int code) {
  int initialized = 0, finalized = 0;
  MPI_Initialized(&initialized);
  MPI_Finalized(&finalized);
  if (initialized && !finalized) MPI_Abort(MPI_COMM_WORLD, code);
}

void Simulation::DistributedDeleter::operator()(Distributed* d) const { delete d; }
Simulation::~Simulation() = default;

void Simulation::start_distributed() {
  mpi_.reset(new Distributed(box_, p_.n, params_.cell_particles));
  Domain& d = mpi_->domain;
  d.partition_all(p_.pos.x(), p_.pos.y(), p_.pos.z(), p_.n);
  std::vector<std::size_t> keep;
  for (std::size_t i = 0; i < p_.n; ++i)
    if (d.owner_of(p_.pos.x()[i], p_.pos.y()[i], p_.pos.z()[i]) == d.rank()) keep.push_back(i);
  keep_particles(p_, keep);
  // RKL2 across ranks (conduction.hpp): its stages run while the ghosts are present.
  mpi_->conduction_sync.global_min = [this](double v) {
    reduce_min(&v, 1);
    return v;
  };
  mpi_->conduction_sync.ghost_values = [this](double* values) {
    const double before = mpi_->halo.stats().seconds;
    mpi_->halo.update_ghost_values(values, mpi_->domain);
    timers_.communication += mpi_->halo.stats().seconds - before;
  };
  conduction_sync_ = &mpi_->conduction_sync;
}

void Simulation::reduce_max(double* values, int count) const {
  if (!mpi_) return;
  const auto t0 = Clock::now();
  MPI_Allreduce(MPI_IN_PLACE, values, count, MPI_DOUBLE, MPI_MAX, mpi_->domain.comm());
  timers_.communication += seconds_since(t0);
}

int Simulation::ranks() const { return mpi_ ? mpi_->domain.size() : 1; }
int Simulation::rank() const { return mpi_ ? mpi_->domain.rank() : 0; }

void Simulation::reduce_sum(double* values, int count) const {
  if (!mpi_) return;
  const auto t0 = Clock::now();
  MPI_Allreduce(MPI_IN_PLACE, values, count, MPI_DOUBLE, MPI_SUM, mpi_->domain.comm());
  timers_.communication += seconds_since(t0);
}

void Simulation::reduce_min(double* values, int count) const {
  if (!mpi_) return;
  const auto t0 = Clock::now();
  MPI_Allreduce(MPI_IN_PLACE, values, count, MPI_DOUBLE, MPI_MIN, mpi_->domain.comm());
  timers_.communication += seconds_since(t0);
}

void Simulation::compute_state_distributed(double dt) {
  Distributed& m = *mpi_;
  Domain& d = m.domain;
  Halo& halo = m.halo;
  auto t0 = Clock::now();
  wrap_positions();
  d.rebalance_if_needed(p_);
  m.migrated += static_cast<long>(d.migrate(p_));
  m.imbalance = d.imbalance(p_.n);
  timers_.communication += seconds_since(t0);

  const bool velocity_gradient =
      params_.balsara && params_.physics.momentum && params_.physics.viscosity;
  DensityStats s;
  double growth = 0.0;
  for (;;) {
    const double halo_before = halo.stats().seconds;
    t0 = Clock::now();
    halo.exchange(p_, d, m.margin);
    double cpu0 = cpu_seconds();
    sort_into_cells();
    timers_.compute_cpu += cpu_seconds() - cpu0;
    halo.reorder(order_);
    grid_.update_cell_hmax(p_.h.data());
    timers_.neighbour_search += seconds_since(t0) - (halo.stats().seconds - halo_before);
    timers_.communication += halo.stats().seconds - halo_before;
    t0 = Clock::now();
    m.h_predicted = p_.h;
    cpu0 = cpu_seconds();
    s = compute_density(p_, grid_, params_.n_ngb, params_.h_tolerance, velocity_gradient,
                        halo.ghost_flags().data());
    timers_.compute_cpu += cpu_seconds() - cpu0;
    timers_.density += seconds_since(t0);
    t0 = Clock::now();
    growth = largest_h_growth(p_, m.h_predicted, halo.ghost_flags(), d.comm());
    timers_.communication += seconds_since(t0);
    if (growth <= m.margin) break;
    // Some h grew past what the halo holds: its density misses neighbours. Back to the
    // predicted h and a halo wide enough for it.
    p_.h = m.h_predicted;
    halo.drop(p_);
    ++halo.stats().redone;
    m.margin = 1.1 * growth;
  }
  // Next step's margin: twice the growth this step needed, never below the minimum. (It
  // was 1.2 x growth: after one redone exchange the margin then never fell below 1.2,
  // which at N = 1e5, N_ngb = 250 in a demixed state meant 0.51 ghosts per particle.)
  m.margin = std::max(kMinMargin, std::min(m.margin, 1.0 + 2.0 * (growth - 1.0)));
  if (s.too_wide >= 0)
    throw NumericalFailure(p_.ids[s.too_wide], "h", p_.h[s.too_wide], time_,
                           "the smoothing length for n_ngb neighbours exceeds the box (the "
                           "whole box holds too few particles): use more particles or a "
                           "smaller n_ngb");
  density_stats_.newton_iterations += s.newton_iterations;
  density_stats_.wide_searches += s.wide_searches;

  t0 = Clock::now();
  const double halo_before = halo.stats().seconds;
  halo.update_after_density(p_, d, velocity_gradient);
  timers_.communication += halo.stats().seconds - halo_before;
  grid_.update_cell_hmax(p_.h.data());
  update_thermodynamics(p_, params_, p_.u_pred.data(), time_);
  timers_.density += seconds_since(t0) - (halo.stats().seconds - halo_before);
  t0 = Clock::now();
  const double cpu0 = cpu_seconds();
  // RKL2 steps: the pass records the conduction pairs, those with ghosts included.
  compute_forces(p_, grid_, params_, limits_.rkl2 ? &conduction_.pairs() : nullptr,
                 halo.ghost_flags().data());
  timers_.compute_cpu += cpu_seconds() - cpu0;
  timers_.forces += seconds_since(t0);
  // The weights of the next repartition (mpi/domain.hpp).
  t0 = Clock::now();
  d.record_work(p_, grid_, halo.ghost_flags().data());
  timers_.neighbour_search += seconds_since(t0);
  // The RKL2 stages exchange the ghosts' values, so they run before the ghosts go.
  if (dt > 0.0 && limits_.rkl2) add_conduction_rate(dt);
  t0 = Clock::now();
  halo.drop(p_);
  check_forces_finite();
  timers_.forces += seconds_since(t0);
}

MpiStats Simulation::mpi_stats() const {
  MpiStats out;
  if (!mpi_) return out;
  const HaloStats& h = mpi_->halo.stats();
  out.ranks = mpi_->domain.size();
  out.rank = mpi_->domain.rank();
  out.ghosts = h.ghosts;
  out.halo_doubles = h.sent_doubles;
  out.migrated = mpi_->migrated;
  out.halo_redone = h.redone;
  out.halo_selection_seconds = h.selection_seconds;
  out.rebalances = mpi_->domain.rebalances();
  out.halo_margin = mpi_->margin;
  out.imbalance = mpi_->imbalance;
  out.work_imbalance = mpi_->domain.last_work_imbalance();
  return out;
}

std::vector<double> Simulation::gather(const std::string& field) const {
  // Rows of (id, value...) from every rank to rank 0, placed there by id.
  const auto f = find_field(p_, field);
  const Vec3Array* vec = f.vec;
  const Scalars* scalar = f.scalar;
  if ((!vec && !scalar) || (scalar && scalar->size() != p_.n))
    throw std::invalid_argument("gather: no per-particle field '" + field + "' in use");
  if (!mpi_) throw std::logic_error("gather: a serial simulation has no ranks");
  const int width = vec ? 3 : 1;
  std::vector<double> rows;
  rows.reserve(p_.n * (width + 1));
  for (std::size_t i = 0; i < p_.n; ++i) {
    rows.push_back(id_to_double(p_.ids[i]));
    if (vec) {
      rows.insert(rows.end(), {vec->x()[i], vec->y()[i], vec->z()[i]});
    } else {
      rows.push_back((*scalar)[i]);
    }
  }
  const Domain& d = mpi_->domain;
  int count = static_cast<int>(rows.size());
  std::vector<int> counts(d.size()), displ(d.size());
  MPI_Gather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, d.comm());
  std::vector<double> all;
  if (d.rank() == 0) {
    long total = 0;
    for (int r = 0; r < d.size(); ++r) {
      displ[r] = static_cast<int>(total);
      total += counts[r];
    }
    all.resize(static_cast<std::size_t>(total));
  }
  MPI_Gatherv(rows.data(), count, MPI_DOUBLE, all.data(), counts.data(), displ.data(), MPI_DOUBLE,
              0, d.comm());
  std::vector<double> out;
  if (d.rank() != 0) return out;
  out.assign(n_global_ * width, 0.0);
  for (std::size_t k = 0; k < all.size(); k += width + 1) {
    const std::int64_t id = double_to_id(all[k]);
    for (int c = 0; c < width; ++c) out[static_cast<std::size_t>(id) * width + c] = all[k + 1 + c];
  }
  return out;
}

}  // namespace spinodal
