// The shared time step: the smallest of the Courant, acceleration, conduction and
// temperature-change limits over all particles, and dt_max. Every particle sits on this one level,
// which the paper's binary hierarchy reduces to when no particle needs a smaller step than the
// largest.
#pragma once

#include "spinodal/params.hpp"
#include "spinodal/particles.hpp"

namespace spinodal {

struct TimeStepLimits {
  double dt;       // the step to take
  double courant;  // min_i courant h_i / v_sig,i
  double acceleration;
  double conduction;           // the conduction limit on the step (RKL2: its max_stages step)
  double temperature;          // min_i temperature_factor T_i / |dT_i/dt|
  double conduction_explicit;  // min_i conduction_factor h_i^2 k_b / kappa0
  bool rkl2;                   // conduction by RKL2 in the next step (conduction.hpp)
};

// The particles' own minima, before dt_max and the choice of conduction integrator
// (across ranks, each rank's minima are reduced first: mpi/distributed.cpp).
struct ParticleLimits {
  double courant, acceleration, conduction_explicit, temperature;
};
ParticleLimits particle_limits(const Particles& p, const Params& params);

// The step from the minima over every particle (of every rank), and whether it takes
// conduction by RKL2. `rkl2_before`: the step just taken had RKL2 conduction (for the switch from
// explicit conduction to RKL2, whose first step is capped at twice the explicit limit: its opening
// half kick still uses the explicit rate).
TimeStepLimits combine_limits(const ParticleLimits& m, const Params& params,
                              bool rkl2_before = true);
// Both in one, for one rank or a serial run.
TimeStepLimits next_time_step(const Particles& p, const Params& params, bool rkl2_before = true);

}  // namespace spinodal
