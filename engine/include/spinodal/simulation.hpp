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
// Across MPI ranks the same step, with the hooks of decomposition.hpp around the
// neighbour search and the passes (mpi/distributed.cpp) and the reductions global.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "spinodal/cell_grid.hpp"
#include "spinodal/conduction.hpp"
#include "spinodal/decomposition.hpp"
#include "spinodal/density.hpp"
#include "spinodal/params.hpp"
#include "spinodal/particles.hpp"
#include "spinodal/timers.hpp"
#include "spinodal/timestep.hpp"

namespace spinodal {

class Simulation {
 public:
  // Arrays in row-major (N, 3) layout for vectors; positions are wrapped into the box.
  //
  // distributed: one run across the ranks of MPI_COMM_WORLD (decomposition.hpp, mpi/;
  // needs a build with SPINODAL_MPI). Every rank passes all n particles; each keeps those
  // of its domain, particles keep their index in these arrays as id, and everything by id
  // below takes arrays of all n. Reductions (energies, momentum, mean T, the step, RKL2's
  // stages) are global; particles() holds this rank's particles only.
  Simulation(std::size_t n, const double* pos, const double* vel, const double* mass,
             const double* u, const std::array<double, 3>& box, const Params& params,
             bool distributed = false);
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

  // One run across MPI ranks or not, and the particles of all ranks.
  bool distributed() const { return distributed_; }
  std::size_t n_global() const { return n_global_; }
  // The ranks of the run (one process when serial): its collectives and counters.
  const Decomposition& decomposition() const { return *decomposition_; }
  const Communicator& comm() const { return decomposition_->comm(); }
  // A real per-particle field in use (particle_fields.hpp) of every rank, on rank 0 in id
  // order (n_global * components values, vectors as (n, 3) rows); empty on the other
  // ranks. Collective.
  std::vector<double> gather(const std::string& field) const;
  // Sets a field of the saved state (particle_fields.hpp: kSaved, not kFixed) of this
  // rank's particles from an array of all n_global in id order: a saved state resumed on
  // any number of ranks, followed by restore().
  void set_field_by_id(const std::string& field, const double* values);

 private:
  void check_forces_finite() const;  // NumericalFailure at the first non-finite a or du/dt
  TimeStepLimits global_time_step(bool rkl2_before = true) const;
  DensityStats neighbours_and_density(bool velocity_gradient);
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
  bool distributed_ = false;
  std::unique_ptr<Decomposition> decomposition_;
};

// Compiler and flags the engine was built with (for provenance and benchmarks).
const char* build_compiler();
const char* build_flags();

}  // namespace spinodal
