// A simulation: particles in a periodic box advanced by kick-drift-kick leapfrog with a
// shared, adaptive step (paper sec. II A), then coupled to the heat bath (sec. II B).
//
// One step of length dt:
//   v += a dt/2, u += du/dt dt/2                 (kick)
//   x += v dt                                    (drift)
//   v_pred = v + a dt/2, u_pred = u + du/dt dt/2 (prediction used by the forces)
//   neighbour search, density (eq. 5, 7), equation of state (eqs. 12-13), forces (6, 8-11)
//   (RKL2: du/dt += conduction's change over dt from u, at the new positions; conduction.hpp)
//   v += a dt/2, u += du/dt dt/2                 (kick)
//   thermostat (eqs. 14-16), next dt
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "spinodal/cell_grid.hpp"
#include "spinodal/conduction.hpp"
#include "spinodal/density.hpp"
#include "spinodal/params.hpp"
#include "spinodal/particles.hpp"
#include "spinodal/timestep.hpp"

namespace spinodal {

// Wall-clock seconds spent in each part of the steps so far.
struct Timers {
  double neighbour_search = 0.0;  // cell build and reordering
  double density = 0.0;           // smoothing lengths, density, grad-h, equation of state
  double forces = 0.0;
  double conduction = 0.0;  // RKL2 super-steps (conduction.hpp); 0 when in the force pass
  double other = 0.0;       // kicks, drift, thermostat, time step
  // MPI (mpi/distributed.cpp): halo selection and exchanges, migration, reductions.
  double communication = 0.0;
  // MPI: CPU seconds of the cell sort, density and force passes (not wall time).
  double compute_cpu = 0.0;
};

// Counters of a run across MPI ranks (this rank's, unless said otherwise).
struct MpiStats {
  int ranks = 1, rank = 0;
  long ghosts = 0;                      // ghosts received, summed over steps
  long halo_doubles = 0;                // doubles sent in halo exchanges, summed over steps
  long migrated = 0;                    // particles that left this rank
  long halo_redone = 0;                 // halo exchanges redone because an h outgrew the margin
  double halo_selection_seconds = 0.0;  // choosing ghosts (in the communication time)
  long rebalances = 0;                  // repartitions of the cells
  double halo_margin = 0.0;             // the present margin (mpi/halo.hpp)
  double imbalance = 1.0;               // largest owned count over the mean, all ranks (last step)
  double work_imbalance = 1.0;  // the same for the counted pair work (mpi/domain.hpp), last step
};

class Simulation {
 public:
  // Arrays in row-major (N, 3) layout for vectors; positions are wrapped into the box.
  //
  // distributed: one run across the ranks of MPI_COMM_WORLD (mpi/domain.hpp, halo.hpp; needs
  // a build with SPINODAL_MPI). Every rank passes all n particles; each keeps those of
  // its domain, particles keep their index in these arrays as id, and everything by id
  // below takes arrays of all n. Conduction then runs in the force pass (RKL2's stages
  // would need a halo exchange each). Reductions (energies, momentum, mean T, the step)
  // are global; particles() holds this rank's particles only.
  Simulation(std::size_t n, const double* pos, const double* vel, const double* mass,
             const double* u, const std::array<double, 3>& box, const Params& params,
             bool distributed = false);
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  void step();
  void advance_steps(long n_steps);
  // Advances to exactly t_end (the last step is shortened), or until more than
  // max_wall_seconds have passed (then time() < t_end). Returns the steps taken.
  long advance_to(double t_end, double max_wall_seconds = 1e300);

  // Set the internal energy or temperature of every particle (arrays in particle-id
  // order, i.e. the order of the initial conditions), or velocities; forces are
  // recomputed before the next step.
  void set_u_by_id(const double* u);
  void set_temperature_by_id(const double* T);
  void set_temperature(double T);
  void set_velocity_by_id(const double* vel);

  // Restores a saved state (all arrays in internal order, as returned by the views).
  // dt_prev: the last step's length, the h prediction's history (0: none).
  void restore(double time, long step, double dt_next, double bath_energy, double dt_prev);

  double time() const { return time_; }
  long step_count() const { return step_; }
  double dt_next() const { return dt_next_; }
  double dt_prev() const { return dt_prev_; }
  // Energy the heat bath has added since t = 0 (negative when it cooled the fluid).
  double bath_energy() const { return bath_energy_; }
  const TimeStepLimits& limits() const { return limits_; }
  const Params& params() const { return params_; }
  const std::array<double, 3>& box() const { return box_; }
  Particles& particles() { return p_; }
  const Particles& particles() const { return p_; }
  const CellGrid& grid() const { return grid_; }
  // The conduction stepper and the pairs the last RKL2 force pass recorded (for tests).
  ConductionStepper& conduction() { return conduction_; }
  const Timers& timers() const { return timers_; }
  const DensityStats& density_stats() const { return density_stats_; }
  // RKL2 stages of the last step, and of all steps so far.
  int conduction_stages() const { return conduction_stages_; }
  long conduction_stages_total() const { return conduction_stages_total_; }

  // Bytes held by the particle arrays, the cell grid and the step's scratch buffers.
  std::size_t memory_bytes() const;

  double kinetic_energy() const;
  double internal_energy() const;
  std::array<double, 3> momentum() const;
  double mean_temperature() const;

  // MPI: ranks of the run (1 when serial), this rank, the particles of all ranks.
  bool distributed() const { return mpi_ != nullptr; }
  int ranks() const;
  int rank() const;
  std::size_t n_global() const { return n_global_; }
  MpiStats mpi_stats() const;
  // A per-particle field of every rank, on rank 0 in id order (n_global * width values,
  // vectors as (n, 3) rows); empty on the other ranks. Collective. Fields: pos, vel, acc,
  // mass, u, h, rho, T, P, c, f, dudt, vsig, drho_dt, rho_rate_prev.
  std::vector<double> gather(const std::string& field) const;
  // Sets a state field of this rank's particles from an array of all n_global in id order
  // (pos, vel, acc, u, h, rho, f, P, T, c, dudt, vsig, drho_dt, rho_rate_prev): a saved state
  // resumed on any number of ranks, followed by restore().
  void set_field_by_id(const std::string& field, const double* values);
  // True when `flag` is true on any rank (collective; the flag itself when serial).
  bool any_rank(bool flag) const;
  // In-place sum, min or max over the ranks (collective; no-ops when serial).
  void reduce_sum(double* values, int count) const;
  void reduce_min(double* values, int count) const;
  void reduce_max(double* values, int count) const;

 private:
  void check_forces_finite() const;  // NumericalFailure at the first non-finite a or du/dt
  struct Distributed;                // mpi/distributed.cpp
  void start_distributed();          // the initial partition; keeps this rank's particles
  void compute_state_distributed(double dt);
  TimeStepLimits global_time_step(bool rkl2_before = true) const;
  void distributed_thermostat(double dt);

  void wrap_positions();
  void sort_into_cells();
  // Neighbour search + density + EOS + forces at the predicted state; with RKL2, the
  // conduction rate over a step dt (> 0) from the half-step energies p.u.
  void compute_state(double dt);
  void add_conduction_rate(double dt);
  void refresh_derived();  // T, P, c from the final u (for views and diagnostics)
  void prepare_forces();   // forces and dt at the current state (v_pred = v, u_pred = u)

  Params params_;
  std::array<double, 3> box_;
  Particles p_;
  CellGrid grid_;
  double time_ = 0.0;
  long step_ = 0;
  double dt_next_ = 0.0;
  double dt_prev_ = 0.0;  // the last step, for the h prediction (0: no history)
  double bath_energy_ = 0.0;
  TimeStepLimits limits_{};
  bool density_valid_ = false;  // positions unchanged since the last density pass
  bool forces_stale_ = false;
  mutable Timers timers_;  // mutable: the const reductions count their communication time
  DensityStats density_stats_;
  ConductionStepper conduction_;
  std::vector<double> conduction_du_;
  int conduction_stages_ = 0;
  long conduction_stages_total_ = 0;
  std::vector<std::int64_t> order_;
  std::vector<double> scratch_;
  std::vector<std::int64_t> scratch_id_;
  std::size_t n_global_ = 0;
  struct DistributedDeleter {
    void operator()(Distributed* d) const;  // where Distributed is complete
  };
  std::unique_ptr<Distributed, DistributedDeleter> mpi_;
  const ConductionSync* conduction_sync_ = nullptr;  // across ranks: RKL2's exchanges
};

// MPI, if this process started it (a distributed Simulation does): finalize at a clean
// exit; abort the whole job when one rank fails (the others would wait for it forever).
// No-ops without SPINODAL_MPI or when MPI was never started.
void finalize_mpi();
void abort_mpi(int code);

// Compiler and flags the engine was built with (for provenance and benchmarks).
const char* build_compiler();
const char* build_flags();

}  // namespace spinodal
