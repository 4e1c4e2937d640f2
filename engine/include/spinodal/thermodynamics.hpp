// Per-particle equation of state: T, P and signal speed from rho and the predicted u,
// with the checks that stop a run on an unphysical state.
#pragma once

#include "spinodal/params.hpp"
#include "spinodal/particles.hpp"

namespace spinodal {

// Fills p.T, p.P, p.c (the signal speed of the Courant condition) and p.c_visc (the
// viscosity's sound speed, params.viscosity_sound_speed) from p.rho and `u` (the
// predicted u during a step). Throws NumericalFailure for rho >= 1/b, T <= 0 or any
// non-finite value.
void update_thermodynamics(Particles& p, const Params& params, const double* u, double time);

}  // namespace spinodal
