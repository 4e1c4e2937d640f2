// Where the time of a run goes, part by part (Simulation::timers()).
#pragma once

namespace spinodal {

// Wall-clock seconds spent in each part of the steps so far; communication across ranks
// is counted apart from the part it happens in.
struct Timers {
  double neighbour_search = 0.0;  // cell build and reordering
  double density = 0.0;           // smoothing lengths, density, grad-h, equation of state
  double forces = 0.0;
  double conduction = 0.0;  // RKL2 super-steps (conduction.hpp); 0 when in the force pass
  double other = 0.0;       // kicks, drift, thermostat, time step
  // Across ranks (mpi/): halo selection and exchanges, migration, reductions.
  double communication = 0.0;
  // CPU seconds of the cell sort, density and force passes (not wall time).
  double compute_cpu = 0.0;
};

}  // namespace spinodal
