#include "spinodal/simulation.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <stdexcept>
#include <string>

#include "spinodal/errors.hpp"
#include "spinodal/forces.hpp"
#include "spinodal/kernel.hpp"
#include "spinodal/thermodynamics.hpp"
#include "spinodal/thermostat.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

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

// Wall time of the parts of a step, without what their collectives took (counted apart,
// as communication): lap(timer) adds the time since the last lap to `timer`.
class Stopwatch {
 public:
  explicit Stopwatch(const Timers& timers) : timers_(timers) { restart(); }
  void lap(double& timer) {
    timer += seconds_since(t0_) - (timers_.communication - comm0_);
    restart();
  }
  void restart() {
    t0_ = Clock::now();
    comm0_ = timers_.communication;
  }

 private:
  const Timers& timers_;
  Clock::time_point t0_;
  double comm0_ = 0.0;
};

using ArrayMap = Eigen::Map<const Eigen::ArrayXd>;

void check_params(const Params& p, const std::array<double, 3>& box, std::size_t n) {
  auto fail = [](const std::string& what) { throw std::invalid_argument(what); };
  if (n == 0) fail("no particles");
  for (double L : box)
    if (!(L > 0.0) || !std::isfinite(L)) fail("box_size: every side must be positive and finite");
  // A particle's own kernel holds (4 pi/3) h^3 W(0, h) = (4 pi/3) norm = 20.6 of its
  // masses (Wendland C4), whatever h: below that no h solves the neighbour criterion.
  if (p.n_ngb < kMinNeighbours)
    fail("n_ngb must be >= " + std::to_string(kMinNeighbours) +
         ": a particle's own Wendland C4 kernel already holds 20.6 of its masses (got " +
         std::to_string(p.n_ngb) + ")");
  if (!(p.eos.k_b > 0.0)) fail("k_b must be > 0");
  if (p.eos.a < 0.0 || p.eos.b < 0.0) fail("a and b must be >= 0");
  if (p.alpha_visc < 0.0) fail("alpha_visc must be >= 0");
  if (!(p.gadget_gamma > 0.0)) fail("gadget_gamma must be > 0");
  if (p.kappa0 < 0.0) fail("kappa0 must be >= 0");
  if (!(p.dt_max > 0.0)) fail("dt_max must be > 0");
  if (!(p.courant > 0.0)) fail("courant must be > 0");
  if (p.thermostat != ThermostatKind::none && !(p.T0 > 0.0)) fail("T0 must be > 0");
  if (p.thermostat == ThermostatKind::timescale && !(p.tau > 0.0))
    fail("tau must be > 0 for the time-scale thermostat");
  if (p.threads < 0) fail("threads must be >= 0");
  if (p.sum_slots < 1 || p.sum_slots > kMaxSumSlots)
    fail("sum_slots must be in [1, " + std::to_string(kMaxSumSlots) + "]");
  if (!(p.h_tolerance > 0.0 && p.h_tolerance < 0.1)) fail("h_tolerance must be in (0, 0.1)");
  if (!(p.cell_particles > 0.0)) fail("cell_particles must be > 0");
  if (p.conduction_max_stages < 2) fail("conduction_max_stages must be >= 2");
  if (!(p.conduction_rkl2_ratio >= 1.0)) fail("conduction_rkl2_ratio must be >= 1");
}

}  // namespace

Simulation::Simulation(std::size_t n, const double* pos, const double* vel, const double* mass,
                       const double* u, const std::array<double, 3>& box, const Params& params,
                       bool distributed)
    : params_(params), box_(box), n_global_(n) {
  check_params(params, box, n);
  params_.select_path = resolve_select_path(params.select_path);
#ifdef _OPENMP
  if (params.threads > 0) omp_set_num_threads(params.threads);
#endif
  p_.resize(n);
  double total_mass = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    p_.pos.x()[i] = pos[3 * i];
    p_.pos.y()[i] = pos[3 * i + 1];
    p_.pos.z()[i] = pos[3 * i + 2];
    p_.vel.x()[i] = vel[3 * i];
    p_.vel.y()[i] = vel[3 * i + 1];
    p_.vel.z()[i] = vel[3 * i + 2];
    p_.mass[i] = mass[i];
    p_.u[i] = u[i];
    p_.ids[i] = static_cast<std::int64_t>(i);
    if (!(mass[i] > 0.0)) throw std::invalid_argument("mass: every particle mass must be > 0");
    total_mass += mass[i];
  }
  distributed_ = distributed;
  if (distributed) {
    wrap_positions();
    decomposition_ = make_distributed(p_, box_, params_, timers_);
  } else {
    decomposition_ = std::make_unique<Decomposition>();
  }
  // First guess of h from the mean density; the density pass solves it exactly.
  const double mean_rho = total_mass / (box[0] * box[1] * box[2]);
  const double half_box = 0.5 * std::min({box[0], box[1], box[2]});
  for (std::size_t i = 0; i < p_.n; ++i) {  // across ranks, this rank's particles
    const double h = std::cbrt(3.0 * params.n_ngb * p_.mass[i] / (4.0 * kPi * mean_rho));
    p_.h[i] = std::min(h, 0.99 * half_box);
  }
  // Compute forces and the first step now, so that every view is filled.
  prepare_forces();
  refresh_derived();
}

void Simulation::wrap_positions() {
  for (int d = 0; d < 3; ++d) {
    double* x = p_.pos.data.data() + d * p_.n;
    const double L = box_[d];
    for (std::size_t i = 0; i < p_.n; ++i) {
      double xi = x[i];
      if (xi < 0.0 || xi >= L) {
        xi -= L * std::floor(xi / L);
        if (xi >= L) xi = 0.0;  // -tiny wraps to L in floating point
        x[i] = xi;
      }
    }
  }
}

void Simulation::sort_into_cells() {
  const double volume = box_[0] * box_[1] * box_[2];
  // Across ranks, the cells of the serial run (from all particles): mpi/domain.hpp cuts those.
  const double n_cells_from = static_cast<double>(n_global_);
  const double cell_edge = std::cbrt(params_.cell_particles * volume / n_cells_from);
  grid_.build(p_.pos.x(), p_.pos.y(), p_.pos.z(), p_.n, box_, cell_edge, order_);
  permute_particles(p_, order_, scratch_, scratch_id_);
}

void Simulation::compute_state(double dt) {
  Decomposition& d = *decomposition_;
  Stopwatch watch(timers_);
  if (!density_valid_) {
    wrap_positions();
    d.distribute(p_);
    watch.lap(timers_.neighbour_search);
    const bool velocity_gradient =
        params_.balsara && params_.physics.momentum && params_.physics.viscosity;
    const DensityStats s = neighbours_and_density(velocity_gradient);
    watch.restart();
    if (s.too_wide >= 0)
      throw NumericalFailure(p_.ids[s.too_wide], "h", p_.h[s.too_wide], time_,
                             "the smoothing length for n_ngb neighbours exceeds the box (the "
                             "whole box holds too few particles): use more particles or a "
                             "smaller n_ngb");
    density_stats_.newton_iterations += s.newton_iterations;
    density_stats_.wide_searches += s.wide_searches;
    d.after_density(p_, velocity_gradient);
    grid_.update_cell_hmax(p_.h.data());
    // Frozen particles keep their density: one density pass serves the whole run (on one
    // process: across ranks the ghosts are gone after every pass).
    density_valid_ = !params_.physics.momentum && !distributed_;
  }
  update_thermodynamics(p_, params_, p_.u_pred.data(), time_);
  watch.lap(timers_.density);
  const double cpu0 = cpu_seconds();
  // RKL2 steps: the force pass records the conduction pairs instead (conduction.hpp),
  // those with ghosts included.
  compute_forces(p_, grid_, params_, limits_.rkl2 ? &conduction_.pairs() : nullptr,
                 d.ghost_flags());
  timers_.compute_cpu += cpu_seconds() - cpu0;
  watch.lap(timers_.forces);
  d.after_forces(p_, grid_);
  watch.lap(timers_.neighbour_search);
  // The RKL2 stages exchange the ghosts' values, so they run before the ghosts go.
  if (dt > 0.0 && limits_.rkl2) add_conduction_rate(dt);
  watch.restart();
  d.drop_ghosts(p_);
  check_forces_finite();
  watch.lap(timers_.forces);
}

// The neighbour search and the density pass (eqs. 5, 7) of this rank's particles, with
// the ghosts of the others; redone with a wider halo while an h outgrows it.
DensityStats Simulation::neighbours_and_density(bool velocity_gradient) {
  Decomposition& d = *decomposition_;
  for (;;) {
    Stopwatch watch(timers_);
    d.add_ghosts(p_);
    double cpu0 = cpu_seconds();
    sort_into_cells();
    timers_.compute_cpu += cpu_seconds() - cpu0;
    d.reorder(order_);
    grid_.update_cell_hmax(p_.h.data());
    watch.lap(timers_.neighbour_search);
    d.before_density(p_);
    cpu0 = cpu_seconds();
    const DensityStats s =
        compute_density(p_, grid_, params_.n_ngb, params_.h_tolerance, params_.sum_slots,
                        params_.select_path, velocity_gradient, d.ghost_flags());
    timers_.compute_cpu += cpu_seconds() - cpu0;
    watch.lap(timers_.density);
    if (d.density_complete(p_)) return s;
  }
}

void Simulation::check_forces_finite() const {
  for (std::size_t i = 0; i < p_.n; ++i) {
    const double a = p_.acc.x()[i] + p_.acc.y()[i] + p_.acc.z()[i];
    if (!std::isfinite(a))
      throw NumericalFailure(p_.ids[i], "acceleration", a, time_, "non-finite acceleration");
    if (!std::isfinite(p_.dudt[i]))
      throw NumericalFailure(p_.ids[i], "du/dt", p_.dudt[i], time_, "non-finite du/dt");
  }
}

void Simulation::add_conduction_rate(double dt) {
  const auto t0 = Clock::now();
  conduction_du_.resize(p_.n);
  // The hydrodynamic du/dt of this force pass is the source (conduction.hpp).
  const double comm0 = timers_.communication;
  conduction_stages_ =
      conduction_.increment(p_, params_, dt, p_.u.data(), p_.dudt.data(), conduction_du_.data(),
                            decomposition_->conduction_sync());
  conduction_stages_total_ += conduction_stages_;
  if (conduction_stages_ > 0) {
    const double inv_dt = 1.0 / dt;
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < p_.n; ++i) p_.dudt[i] += conduction_du_[i] * inv_dt;
  }
  // (The stages' exchanges across ranks count as communication.)
  timers_.conduction += seconds_since(t0) - (timers_.communication - comm0);
}

void Simulation::refresh_derived() { update_thermodynamics(p_, params_, p_.u.data(), time_); }

void Simulation::step() {
  if (forces_stale_) prepare_forces();
  auto t0 = Clock::now();
  // Reductions across ranks count as communication, not here.
  double comm0 = timers_.communication;
  const double dt = dt_next_;
  const double half = 0.5 * dt;
  std::size_t n = p_.n;
  const bool momentum = params_.physics.momentum;
  if (momentum) {
#pragma omp parallel for schedule(static)
    for (std::size_t k = 0; k < 3 * n; ++k) {
      p_.vel.data[k] += half * p_.acc.data[k];
      p_.pos.data[k] += dt * p_.vel.data[k];
      p_.vel_pred.data[k] = p_.vel.data[k] + half * p_.acc.data[k];
    }
    // Predict h from the continuity equation (h^3 rho = const), so that the density pass
    // usually converges at its first evaluation (density.hpp).
    const double dt_prev = dt_prev_;
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      const double g = p_.drho_dt[i] / p_.rho[i];
      p_.h[i] = predicted_h(p_.h[i], g, p_.rho_rate_prev[i], dt, dt_prev);
      p_.rho_rate_prev[i] = g;
    }
    dt_prev_ = dt;
  }
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    p_.u[i] += half * p_.dudt[i];
    p_.u_pred[i] = p_.u[i] + half * p_.dudt[i];
  }
  timers_.other += seconds_since(t0) - (timers_.communication - comm0);

  time_ += dt;
  compute_state(dt);

  t0 = Clock::now();
  comm0 = timers_.communication;
  n = p_.n;  // across ranks, particles migrate in compute_state
  if (momentum) {
#pragma omp parallel for schedule(static)
    for (std::size_t k = 0; k < 3 * n; ++k) p_.vel.data[k] += half * p_.acc.data[k];
  }
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) p_.u[i] += half * p_.dudt[i];
  if (params_.thermostat != ThermostatKind::none) {
    const double before = internal_energy();
    apply_thermostat(p_, params_, dt, mean_temperature());
    bath_energy_ += internal_energy() - before;
  }
  refresh_derived();
  ++step_;
  limits_ = global_time_step(limits_.rkl2);
  dt_next_ = limits_.dt;
  timers_.other += seconds_since(t0) - (timers_.communication - comm0);
}

void Simulation::advance_steps(long n_steps) {
  for (long k = 0; k < n_steps; ++k) step();
}

long Simulation::advance_to(double t_end, double max_wall_seconds) {
  long taken = 0;
  const auto start = Clock::now();
  // A step shorter than 1e-12 of the time is round-off, not a step.
  while (time_ < t_end - 1e-12 * std::max(1.0, std::abs(t_end))) {
    if (forces_stale_) prepare_forces();
    const double remaining = t_end - time_;
    if (dt_next_ > remaining) dt_next_ = remaining;
    step();
    ++taken;
    // Across ranks every rank must take the same steps: the slowest clock decides.
    if (comm().any(seconds_since(start) > max_wall_seconds)) break;
  }
  return taken;
}

std::vector<double> Simulation::gather(const std::string& field) const {
  const auto f = find_field(p_, field);
  if ((!f.vec && !f.scalar) || (f.scalar && f.scalar->size() != p_.n))
    throw std::invalid_argument("gather: no per-particle field '" + field + "' in use");
  // Rows of (id, value...) from every rank to rank 0, placed there by id.
  const int width = f.info.components;
  std::vector<double> rows;
  rows.reserve(p_.n * (width + 1));
  for (std::size_t i = 0; i < p_.n; ++i) {
    rows.push_back(static_cast<double>(p_.ids[i]));  // exact below 2^53
    if (f.vec)
      rows.insert(rows.end(), {f.vec->x()[i], f.vec->y()[i], f.vec->z()[i]});
    else
      rows.push_back((*f.scalar)[i]);
  }
  const std::vector<double> all = comm().gather(std::move(rows));
  std::vector<double> out;
  if (comm().rank() != 0) return out;
  out.assign(n_global_ * width, 0.0);
  for (std::size_t k = 0; k < all.size(); k += width + 1) {
    const auto id = static_cast<std::size_t>(all[k]);
    for (int c = 0; c < width; ++c) out[id * width + c] = all[k + 1 + c];
  }
  return out;
}

void Simulation::set_field_by_id(const std::string& field, const double* values) {
  const auto f = find_field(p_, field);
  if ((!f.vec && !f.scalar) || !f.info.has(kSaved) || f.info.has(kFixed))
    throw std::invalid_argument("set_field_by_id: '" + field +
                                "' is not a field of the saved state that may change");
  for (std::size_t i = 0; i < p_.n; ++i) {
    const auto k = static_cast<std::size_t>(p_.ids[i]);
    if (f.vec) {
      f.vec->x()[i] = values[3 * k];
      f.vec->y()[i] = values[3 * k + 1];
      f.vec->z()[i] = values[3 * k + 2];
    } else {
      (*f.scalar)[i] = values[k];
    }
  }
  if (f.vec == &p_.pos) wrap_positions();
}

void Simulation::prepare_forces() {
  p_.vel_pred.data = p_.vel.data;
  p_.u_pred = p_.u;
  const bool conduction = params_.physics.conduction && params_.kappa0 > 0.0 &&
                          params_.conduction_integrator != ConductionIntegrator::in_force_pass;
  // The conduction pairs are recorded whatever the first step's kind, which is known only
  // from the limits at this state: its conduction rate is added once they are.
  limits_.rkl2 = conduction;
  compute_state(0.0);
  limits_ = global_time_step();
  if (conduction) {
    if (!limits_.rkl2) {
      // An explicit first step: the force pass again, with conduction inside it, as the
      // steps that follow compute it (the recorded pairs hold float coefficients, and
      // across ranks they went with the ghosts).
      compute_state(0.0);
      limits_ = global_time_step();
      if (limits_.rkl2) limits_ = global_time_step(false);
    } else {
      // The RKL2 rate belongs to the first step, whose length it changes through the
      // temperature-change limit: once more with the shorter step if it does. The state
      // is computed again with the step known (across ranks the stages need the ghosts,
      // gone with the first pass; serially the same, so that both agree).
      double dt = limits_.dt;
      compute_state(dt);
      TimeStepLimits with_rate = global_time_step();
      if (with_rate.dt < dt) {
        dt = with_rate.dt;
        compute_state(dt);
      }
      with_rate.dt = dt;  // the step the rate was made for
      with_rate.rkl2 = true;
      limits_ = with_rate;
    }
  }
  dt_next_ = limits_.dt;
  forces_stale_ = false;
  dt_prev_ = 0.0;  // a new state: the next h prediction has no rate of a step before
}

void Simulation::set_u_by_id(const double* u) {
  for (std::size_t i = 0; i < p_.n; ++i) p_.u[i] = u[p_.ids[i]];
  forces_stale_ = true;
  refresh_derived();
}

void Simulation::set_temperature_by_id(const double* T) {
  for (std::size_t i = 0; i < p_.n; ++i)
    p_.u[i] = params_.eos.internal_energy(p_.rho[i], T[p_.ids[i]]);
  forces_stale_ = true;
  refresh_derived();
}

void Simulation::set_temperature(double T) {
  for (std::size_t i = 0; i < p_.n; ++i) p_.u[i] = params_.eos.internal_energy(p_.rho[i], T);
  forces_stale_ = true;
  refresh_derived();
}

void Simulation::set_velocity_by_id(const double* vel) {
  for (std::size_t i = 0; i < p_.n; ++i) {
    const std::int64_t k = p_.ids[i];
    p_.vel.x()[i] = vel[3 * k];
    p_.vel.y()[i] = vel[3 * k + 1];
    p_.vel.z()[i] = vel[3 * k + 2];
  }
  forces_stale_ = true;
}

void Simulation::restore(double time, long step, double dt_next, double bath_energy,
                         double dt_prev) {
  bath_energy_ = bath_energy;
  dt_prev_ = dt_prev;
  time_ = time;
  step_ = step;
  dt_next_ = dt_next;
  forces_stale_ = false;
  density_valid_ = false;
  limits_ = global_time_step();
  dt_next_ = dt_next;
}

std::size_t Simulation::memory_bytes() const {
  const std::size_t bytes = spinodal::memory_bytes(p_) + scratch_.capacity() * sizeof(double) +
                            (order_.capacity() + scratch_id_.capacity()) * sizeof(std::int64_t);
  return bytes + grid_.memory_bytes() + conduction_.memory_bytes();
}

double Simulation::kinetic_energy() const {
  const auto n = static_cast<Eigen::Index>(p_.n);
  const ArrayMap m(p_.mass.data(), n), vx(p_.vel.x(), n), vy(p_.vel.y(), n), vz(p_.vel.z(), n);
  double e = 0.5 * (m * (vx.square() + vy.square() + vz.square())).sum();
  comm().reduce(&e, 1, Reduction::sum);
  return e;
}

double Simulation::internal_energy() const {
  const auto n = static_cast<Eigen::Index>(p_.n);
  double e = (ArrayMap(p_.mass.data(), n) * ArrayMap(p_.u.data(), n)).sum();
  comm().reduce(&e, 1, Reduction::sum);
  return e;
}

std::array<double, 3> Simulation::momentum() const {
  const auto n = static_cast<Eigen::Index>(p_.n);
  const ArrayMap m(p_.mass.data(), n);
  std::array<double, 3> P = {(m * ArrayMap(p_.vel.x(), n)).sum(),
                             (m * ArrayMap(p_.vel.y(), n)).sum(),
                             (m * ArrayMap(p_.vel.z(), n)).sum()};
  comm().reduce(P.data(), 3, Reduction::sum);
  return P;
}

double Simulation::mean_temperature() const {
  double sum = temperature_sum(p_, params_.eos);
  comm().reduce(&sum, 1, Reduction::sum);
  return sum / static_cast<double>(n_global_);
}

TimeStepLimits Simulation::global_time_step(bool rkl2_before) const {
  ParticleLimits m = particle_limits(p_, params_);
  // Across ranks, every limit is the minimum over all ranks, and so is the RKL2 choice
  // made from them: every rank takes the same step, with the same stages.
  double v[4] = {m.courant, m.acceleration, m.conduction_explicit, m.temperature};
  comm().reduce(v, 4, Reduction::min);
  m = {v[0], v[1], v[2], v[3]};
  return combine_limits(m, params_, rkl2_before);
}

#ifndef SPINODAL_COMPILER
#define SPINODAL_COMPILER "unknown"
#endif
#ifndef SPINODAL_FLAGS
#define SPINODAL_FLAGS "unknown"
#endif
const char* build_compiler() { return SPINODAL_COMPILER; }
const char* build_flags() { return SPINODAL_FLAGS; }

}  // namespace spinodal
